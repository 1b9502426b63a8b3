name: pipe_03
category: pipe
cylindrical: true
source: procedural
sdf: sdf/objects/pipe_03.sdf
mass_kg: 0.145353
extent_m:
- 0.077084
- 0.077084
- 0.1
convex_pieces: 12
volume_error: 0.01664
decomposition: coacd
flatness: 1.0
volume_m3: 0.0002907061
drops:
  n: 100
  seed: 901526526
  unstable: 1
  unstable_fraction: 0.01
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.7000000000000004
generator:
  family: pipe
  seed: 114345248
