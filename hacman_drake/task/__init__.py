"""The task core, written once: the task diagram beside the station, the episode sampler and its
one reset, the rules (success, reward, failures) and the one summary. The gym env, `hacman-drake
run`, the MuJoCo twin's backend and the cross-check are thin drivers of it."""
