name: bottle_04
category: bottle
cylindrical: true
source: procedural
sdf: sdf/objects/bottle_04.sdf
mass_kg: 0.03474
extent_m:
- 0.034641
- 0.034641
- 0.1
convex_pieces: 2
volume_error: 0.00351
decomposition: coacd
flatness: 1.0
volume_m3: 6.947953e-05
drops:
  n: 100
  seed: 4243011367
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5500000000000003
generator:
  family: bottle
  seed: 898229181
