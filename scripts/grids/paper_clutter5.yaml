# The paper's clutter table (Appendix C, tab:cluttered), row "5 scene objects": HACMan on All Objects +
# 6D goals with 5 other objects of the train split in the bin (paper: 0.580; the default,
# 0 scene objects, is 0.833). For a cluster or GPUs (hacman-drake experiment ... --address ADDR).
name: paper-clutter5
methods: [hacman]
variants: [all-6d]
seeds: [0, 1, 2]
steps: 200000
config: paper
workers: 20
cpus_per_trial: 20
eval_episodes: 100
eval_splits: [train]
env_opts: {scene_objects: 5}
