# The paper's Appendix C "Extending Motion Parameters" table (all train objects, 6D goals): HACMan,
# + 6D motion, + 6D contact, + contact offset (paper: 0.833, 0.866, 0.819, 0.800), Regress Contact
# Location without and with 6D motion (paper: 0.243, 0.356), and the two-primitive library (push +
# poke, beyond the paper). 7 methods x 1 variant x 3 seeds at 200k env steps, the paper's learner
# config: 21 trials; for a cluster or GPUs (hacman-drake experiment ... --address ADDR).
name: paper-appendix-c-motion
methods: [hacman, 6d-motion, 6d-contact, contact-offset, regress-location, regress-location-6d-motion, push-poke]
variants: [all-6d]
seeds: [0, 1, 2]
steps: 200000
config: paper
workers: 20
cpus_per_trial: 20
eval_episodes: 100
eval_splits: [train]
