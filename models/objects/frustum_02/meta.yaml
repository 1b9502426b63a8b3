name: frustum_02
category: frustum
cylindrical: true
source: procedural
sdf: sdf/objects/frustum_02.sdf
mass_kg: 0.161388
extent_m:
- 0.1
- 0.1
- 0.076117
convex_pieces: 1
volume_error: 0.00268
decomposition: convex
flatness: 1.3055
volume_m3: 0.0003227753
drops:
  n: 100
  seed: 610464913
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.4500000000000003
generator:
  family: frustum
  seed: 2569502435
