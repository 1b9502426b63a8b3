name: notched_block_01
category: notched_block
cylindrical: false
source: procedural
sdf: sdf/objects/notched_block_01.sdf
mass_kg: 0.185581
extent_m:
- 0.1
- 0.083736
- 0.056037
convex_pieces: 11
volume_error: 0.00142
decomposition: coacd
flatness: 1.4943
volume_m3: 0.0003711629
drops:
  n: 100
  seed: 2938796176
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3750000000000002
generator:
  family: notched_block
  seed: 3229760442
