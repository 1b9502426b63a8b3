name: pipe_02
category: pipe
cylindrical: true
source: procedural
sdf: sdf/objects/pipe_02.sdf
mass_kg: 0.116552
extent_m:
- 0.070201
- 0.070201
- 0.1
convex_pieces: 12
volume_error: 0.02705
decomposition: coacd
flatness: 1.0
volume_m3: 0.0002331044
drops:
  n: 100
  seed: 1448075464
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.7000000000000004
generator:
  family: pipe
  seed: 3356431506
