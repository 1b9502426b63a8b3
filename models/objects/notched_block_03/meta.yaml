name: notched_block_03
category: notched_block
cylindrical: false
source: procedural
sdf: sdf/objects/notched_block_03.sdf
mass_kg: 0.234417
extent_m:
- 0.086188
- 0.1
- 0.061037
convex_pieces: 3
volume_error: 0.00077
decomposition: coacd
flatness: 1.4121
volume_m3: 0.0004688342
drops:
  n: 100
  seed: 3996194060
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.40000000000000024
generator:
  family: notched_block
  seed: 1432905804
