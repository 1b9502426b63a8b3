name: frustum_04
category: frustum
cylindrical: true
source: procedural
sdf: sdf/objects/frustum_04.sdf
mass_kg: 0.044011
extent_m:
- 0.052877
- 0.052877
- 0.1
convex_pieces: 1
volume_error: 0.00321
decomposition: convex
flatness: 1.004
volume_m3: 8.80217e-05
drops:
  n: 100
  seed: 2366079043
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5000000000000002
generator:
  family: frustum
  seed: 3415787066
