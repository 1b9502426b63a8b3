name: can_01
category: can
cylindrical: true
source: procedural
sdf: sdf/objects/can_01.sdf
mass_kg: 0.143292
extent_m:
- 0.065825
- 0.065825
- 0.1
convex_pieces: 4
volume_error: 0.00415
decomposition: coacd
flatness: 1.0
volume_m3: 0.0002865845
drops:
  n: 100
  seed: 462622800
  unstable: 1
  unstable_fraction: 0.01
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5500000000000003
generator:
  family: can
  seed: 1432825147
