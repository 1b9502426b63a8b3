# The paper's Table 5 (baselines): 5 methods x 7 variants x 3 seeds at 200k env steps, the paper's
# learner config. 105 trials; for a cluster or GPUs (hacman-drake experiment ... --address ADDR).
name: paper-table5
methods: [no-location-state, no-location, regress-location-state, regress-location, hacman]
variants: [single-planar, single-6d-fixed-init, single-6d, cylindrical-planar, cylindrical-6d-fixed-init, cylindrical-6d, all-6d]
seeds: [0, 1, 2]
steps: 200000
config: paper
workers: 20
cpus_per_trial: 20
eval_episodes: 100
eval_splits: [train]
