name: cylinder_04
category: cylinder
cylindrical: true
source: procedural
sdf: sdf/objects/cylinder_04.sdf
mass_kg: 0.209058
extent_m:
- 0.07327
- 0.07327
- 0.1
convex_pieces: 1
volume_error: 0.00277
decomposition: convex
flatness: 1.0
volume_m3: 0.0004181151
drops:
  n: 100
  seed: 2367106300
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.6000000000000003
generator:
  family: cylinder
  seed: 1630555539
