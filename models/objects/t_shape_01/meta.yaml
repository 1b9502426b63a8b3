name: t_shape_01
category: t_shape
cylindrical: false
source: procedural
sdf: sdf/objects/t_shape_01.sdf
mass_kg: 0.145686
extent_m:
- 0.1
- 0.060777
- 0.098834
convex_pieces: 3
volume_error: 0.00239
decomposition: coacd
flatness: 1.4832
volume_m3: 0.0002913728
drops:
  n: 100
  seed: 3641994939
  unstable: 2
  unstable_fraction: 0.02
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5000000000000002
generator:
  family: t_shape
  seed: 2847144206
