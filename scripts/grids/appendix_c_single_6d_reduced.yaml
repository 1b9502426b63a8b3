# Reduced-budget Appendix C options on the single-cube 6D variant, sized for this 2-core machine
# (cpu-small learner; not run yet): HACMan, + 6D motion, + 6D contact, + contact offset, Regress
# Contact Location with 6D motion, push + poke. 6 trials of 5000 env steps, one seed.
name: appendix-c-single-6d-reduced
methods: [hacman, 6d-motion, 6d-contact, contact-offset, regress-location-6d-motion, push-poke]
variants: [single-6d]
seeds: [0]
steps: 5000
config: cpu-small
set: [train.eval_every=1000, train.eval_episodes=10]
workers: 1
cpus_per_trial: 1
eval_episodes: 50
eval_splits: [train]
