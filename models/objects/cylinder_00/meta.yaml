name: cylinder_00
category: cylinder
cylindrical: true
source: procedural
sdf: sdf/objects/cylinder_00.sdf
mass_kg: 0.189666
extent_m:
- 0.069789
- 0.069789
- 0.1
convex_pieces: 1
volume_error: 0.0017
decomposition: convex
flatness: 1.0
volume_m3: 0.0003793315
drops:
  n: 100
  seed: 901243215
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.6500000000000004
generator:
  family: cylinder
  seed: 3831201730
