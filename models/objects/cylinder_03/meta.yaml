name: cylinder_03
category: cylinder
cylindrical: true
source: procedural
sdf: sdf/objects/cylinder_03.sdf
mass_kg: 0.089056
extent_m:
- 0.047822
- 0.047822
- 0.1
convex_pieces: 1
volume_error: 0.00056
decomposition: convex
flatness: 1.0
volume_m3: 0.0001781127
drops:
  n: 100
  seed: 3200253290
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5000000000000002
generator:
  family: cylinder
  seed: 364777921
