# The paper's Table 2 (generalisation): HACMan and the baselines on All Objects + 6D goals, trained
# on the train split, evaluated on train, unseen-instance and unseen-category objects.
name: paper-table2
methods: [hacman, regress-location, no-location]
variants: [all-6d]
seeds: [0, 1, 2]
steps: 200000
config: paper
workers: 20
cpus_per_trial: 20
eval_episodes: 100
eval_splits: [train, unseen-instance, unseen-category]
