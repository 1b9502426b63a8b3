# The paper's Table 6 (ablations): 6 methods x 7 variants x 3 seeds at 200k env steps (126 trials).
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
