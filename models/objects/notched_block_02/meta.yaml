name: notched_block_02
category: notched_block
cylindrical: false
source: procedural
sdf: sdf/objects/notched_block_02.sdf
mass_kg: 0.272778
extent_m:
- 0.1
- 0.067533
- 0.088276
convex_pieces: 3
volume_error: 9.0e-05
decomposition: coacd
flatness: 1.3072
volume_m3: 0.0005455559
drops:
  n: 100
  seed: 1884286757
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3500000000000002
generator:
  family: notched_block
  seed: 1941290098
