name: box_02
category: box
cylindrical: false
source: procedural
sdf: sdf/objects/box_02.sdf
mass_kg: 0.130277
extent_m:
- 0.1
- 0.057645
- 0.0452
convex_pieces: 1
volume_error: 0.00692
decomposition: convex
flatness: 1.2753
volume_m3: 0.0002605542
drops:
  n: 100
  seed: 1198685382
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3500000000000002
generator:
  family: box
  seed: 1201711368
