name: t_shape_00
category: t_shape
cylindrical: false
source: procedural
sdf: sdf/objects/t_shape_00.sdf
mass_kg: 0.131711
extent_m:
- 0.1
- 0.059225
- 0.078899
convex_pieces: 3
volume_error: 0.00117
decomposition: coacd
flatness: 1.3322
volume_m3: 0.0002634216
drops:
  n: 100
  seed: 2774424488
  unstable: 1
  unstable_fraction: 0.01
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.4500000000000003
generator:
  family: t_shape
  seed: 163117957
