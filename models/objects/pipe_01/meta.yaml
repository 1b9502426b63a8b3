name: pipe_01
category: pipe
cylindrical: true
source: procedural
sdf: sdf/objects/pipe_01.sdf
mass_kg: 0.204086
extent_m:
- 0.099296
- 0.099296
- 0.1
convex_pieces: 12
volume_error: 0.02848
decomposition: coacd
flatness: 1.0
volume_m3: 0.000408172
drops:
  n: 100
  seed: 2268309360
  unstable: 5
  unstable_fraction: 0.05
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.6500000000000004
generator:
  family: pipe
  seed: 3314821097
