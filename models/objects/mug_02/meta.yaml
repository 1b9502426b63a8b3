name: mug_02
category: mug
cylindrical: false
source: procedural
sdf: sdf/objects/mug_02.sdf
mass_kg: 0.075244
extent_m:
- 0.1
- 0.064272
- 0.074003
convex_pieces: 12
volume_error: 0.14561
decomposition: coacd
flatness: 1.1514
volume_m3: 0.0001504871
drops:
  n: 100
  seed: 4126932580
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5500000000000003
generator:
  family: mug
  seed: 370097564
