name: pipe_00
category: pipe
cylindrical: true
source: procedural
sdf: sdf/objects/pipe_00.sdf
mass_kg: 0.168383
extent_m:
- 0.07801
- 0.07801
- 0.1
convex_pieces: 9
volume_error: 0.02328
decomposition: coacd
flatness: 1.0
volume_m3: 0.0003367655
drops:
  n: 100
  seed: 3374987636
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.7000000000000004
generator:
  family: pipe
  seed: 1754190249
