# Cluttered bins on one 2-core machine (issue 12): HACMan with 1 scene object on single-planar, 2 seeds,
# the budget and seeds of single_planar_reduced.yaml (3000 env steps, cpu-small), so the rows compare
# with that grid's hacman row (no clutter: 0.71 +- 0.07). single-6d is left out: at 3000 steps
# HACMan without clutter is near 0 there (appendix_c_single_6d_reduced at 5000 steps: 0.06), so
# its rows could not show what clutter costs. A clutter step costs about 1.2x (1 object) to 2x
# (5 objects) a plain one (README, Benchmarks).
#   hacman-drake experiment scripts/grids/clutter1_reduced.yaml --out runs/exp-clutter1
name: clutter1-reduced
methods: [hacman]
variants: [single-planar]
seeds: [0, 1]
steps: 3000
config: cpu-small
set: [train.eval_every=1000, train.eval_episodes=10, train.checkpoint_every=500, train.log_every=100]
workers: 2
cpus_per_trial: 2
eval_episodes: 50
eval_splits: [train]
env_opts: {scene_objects: 1}
