# The paper's Appendix C longer episodes: HACMan trained and evaluated with 30-step episodes (paper:
# 95-99.7% success at 30 steps on the four object sets). 1 method x 1 variant x 3 seeds at 200k env
# steps over the train, unseen-instance and unseen-category splits: 3 trials. The episode length is
# recorded in every run's meta (max_steps) and eval results.json.
name: paper-appendix-c-longer-episodes
methods: [hacman]
variants: [all-6d]
seeds: [0, 1, 2]
steps: 200000
config: paper
workers: 20
cpus_per_trial: 20
eval_episodes: 100
eval_splits: [train, unseen-instance, unseen-category]
env_opts: {max_steps: 30}
