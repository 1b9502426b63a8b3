name: box_03
category: box
cylindrical: false
source: procedural
sdf: sdf/objects/box_03.sdf
mass_kg: 0.203172
extent_m:
- 0.1
- 0.059127
- 0.068724
convex_pieces: 1
volume_error: 0.0054
decomposition: convex
flatness: 1.1623
volume_m3: 0.0004063446
drops:
  n: 100
  seed: 1485663070
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3500000000000002
generator:
  family: box
  seed: 3425265760
