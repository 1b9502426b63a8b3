name: bottle_00
category: bottle
cylindrical: true
source: procedural
sdf: sdf/objects/bottle_00.sdf
mass_kg: 0.048175
extent_m:
- 0.043263
- 0.043263
- 0.1
convex_pieces: 2
volume_error: 0.01074
decomposition: coacd
flatness: 1.0
volume_m3: 9.635068e-05
drops:
  n: 100
  seed: 1680122868
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5250000000000002
generator:
  family: bottle
  seed: 198478470
