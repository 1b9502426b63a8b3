# Cluttered bins on one 2-core machine (issue 12): HACMan with 1 scene object on the single-cube
# variants, one seed, the budget of single_planar_reduced.yaml (3000 env steps, cpu-small), so the rows
# compare with that grid's hacman rows (no clutter). Not run yet; a clutter step costs about 1.2x
# (1 object) to 2x (5 objects) a plain one (README, Benchmarks).
#   hacman-drake experiment scripts/grids/clutter1_reduced.yaml --out runs/exp-clutter1
name: clutter1-reduced
methods: [hacman]
variants: [single-planar, single-6d]
seeds: [0]
steps: 3000
config: cpu-small
set: [train.eval_every=1000, train.eval_episodes=10, train.checkpoint_every=500, train.log_every=100]
workers: 2
cpus_per_trial: 2
eval_episodes: 50
eval_splits: [train]
env_opts: {scene_objects: 1}
