name: box_04
category: box
cylindrical: false
source: procedural
sdf: sdf/objects/box_04.sdf
mass_kg: 0.335701
extent_m:
- 0.1
- 0.082672
- 0.081212
convex_pieces: 1
volume_error: 0.00469
decomposition: convex
flatness: 1.018
volume_m3: 0.0006714016
drops:
  n: 100
  seed: 358706739
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3750000000000002
generator:
  family: box
  seed: 3027190704
