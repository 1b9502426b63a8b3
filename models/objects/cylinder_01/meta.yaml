name: cylinder_01
category: cylinder
cylindrical: true
source: procedural
sdf: sdf/objects/cylinder_01.sdf
mass_kg: 0.158558
extent_m:
- 0.06381
- 0.06381
- 0.1
convex_pieces: 1
volume_error: 5.0e-05
decomposition: convex
flatness: 1.0
volume_m3: 0.0003171157
drops:
  n: 100
  seed: 2108429548
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.6000000000000003
generator:
  family: cylinder
  seed: 1634246024
