name: pipe_04
category: pipe
cylindrical: true
source: procedural
sdf: sdf/objects/pipe_04.sdf
mass_kg: 0.19033
extent_m:
- 0.1
- 0.1
- 0.074131
convex_pieces: 12
volume_error: 0.01566
decomposition: coacd
flatness: 1.323
volume_m3: 0.0003806591
drops:
  n: 100
  seed: 1325148892
  unstable: 2
  unstable_fraction: 0.02
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5000000000000002
generator:
  family: pipe
  seed: 4171082813
