name: frustum_03
category: frustum
cylindrical: true
source: procedural
sdf: sdf/objects/frustum_03.sdf
mass_kg: 0.051301
extent_m:
- 0.051341
- 0.051341
- 0.1
convex_pieces: 1
volume_error: 0.00283
decomposition: convex
flatness: 1.0
volume_m3: 0.0001026017
drops:
  n: 100
  seed: 1170133616
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5000000000000002
generator:
  family: frustum
  seed: 1789447716
