name: frustum_01
category: frustum
cylindrical: true
source: procedural
sdf: sdf/objects/frustum_01.sdf
mass_kg: 0.116385
extent_m:
- 0.082981
- 0.082981
- 0.1
convex_pieces: 1
volume_error: 0.00137
decomposition: convex
flatness: 1.0
volume_m3: 0.0002327697
drops:
  n: 100
  seed: 2497476423
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.40000000000000024
generator:
  family: frustum
  seed: 1247995767
