# The reduced grid that fits one 2-core machine (issue 11): every method on single-planar, 2 seeds,
# 3000 env steps each (1000 of them random), cpu-small, greedy success over 50 episodes at the budget.
# At 3000 steps HACMan's own single-planar run was at 0.65 (models/checkpoints/single-planar), so the
# table compares how fast methods learn, not where they end (the paper: 200k steps).
# About 6-7 minutes per trial on this machine with nothing else running; 22 trials.
#   hacman-drake experiment scripts/grids/single_planar_reduced.yaml --out runs/exp-planar
name: single-planar-reduced
methods: [hacman, regress-location, no-location, regress-location-state, no-location-state, global-query,
          greedy, random-location, no-actor-map, goal-pc, goal-transform]
variants: [single-planar]
seeds: [0, 1]
steps: 3000
config: cpu-small
set: [train.eval_every=1000, train.eval_episodes=10, train.checkpoint_every=500, train.log_every=100]
workers: 2
cpus_per_trial: 2
eval_episodes: 50
eval_splits: [train]
