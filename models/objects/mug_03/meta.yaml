name: mug_03
category: mug
cylindrical: false
source: procedural
sdf: sdf/objects/mug_03.sdf
mass_kg: 0.073215
extent_m:
- 0.1
- 0.070561
- 0.060415
convex_pieces: 12
volume_error: 0.12173
decomposition: coacd
flatness: 1.1631
volume_m3: 0.00014643
drops:
  n: 100
  seed: 1000724994
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5500000000000003
generator:
  family: mug
  seed: 4083036044
