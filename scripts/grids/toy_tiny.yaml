# A tiny grid that runs on a laptop in a few minutes (the slow test runs the same one).
name: toy-tiny
methods: [hacman, greedy]
variants: [toy-planar]
seeds: [0, 1]
steps: 300
config: cpu-small
set: [algo.initial_steps=100, train.eval_every=100, train.eval_episodes=5, train.checkpoint_every=100, train.log_every=50]
workers: 1
cpus_per_trial: 1
eval_episodes: 10
in_process: true
