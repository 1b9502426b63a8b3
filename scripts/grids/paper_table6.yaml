# The paper's Table 6 (ablations): 6 methods x 7 variants x 3 seeds at 200k env steps (126 trials).
# Time at the throughput measured on the 2-core CPU machine (scripts/bench_learner.py, quiet):
# the paper config takes 4.49 s per update (2026-12-14) and a run makes 2 updates per env step, so one
# 200k-step trial is ~21 days of learner time there (the env side, ~17-24 steps/s per core, is not the limit
# with 20 workers). With the `cpu` config (0.131 s per update, compiled) ~15 h per trial. Not measured on a GPU.
# 126 trials: ~2,646 trial-days on one such machine; on a cluster, trials run side by side.
name: paper-table6
methods: [random-location, greedy, goal-pc, goal-transform, no-actor-map, hacman]
variants: [single-planar, single-6d-fixed-init, single-6d, cylindrical-planar, cylindrical-6d-fixed-init, cylindrical-6d, all-6d]
seeds: [0, 1, 2]
steps: 200000
config: paper
workers: 20
cpus_per_trial: 20
eval_episodes: 100
eval_splits: [train]
