name: notched_block_04
category: notched_block
cylindrical: false
source: procedural
sdf: sdf/objects/notched_block_04.sdf
mass_kg: 0.243703
extent_m:
- 0.1
- 0.0782
- 0.07982
convex_pieces: 5
volume_error: 0.00228
decomposition: coacd
flatness: 1.0207
volume_m3: 0.0004874065
drops:
  n: 100
  seed: 3674419637
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3500000000000002
generator:
  family: notched_block
  seed: 1244189694
