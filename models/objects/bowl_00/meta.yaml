name: bowl_00
category: bowl
cylindrical: true
source: procedural
sdf: sdf/objects/bowl_00.sdf
mass_kg: 0.132177
extent_m:
- 0.1
- 0.1
- 0.087276
convex_pieces: 12
volume_error: 0.08782
decomposition: coacd
flatness: 1.1238
volume_m3: 0.0002643542
drops:
  n: 100
  seed: 3507651262
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5500000000000003
generator:
  family: bowl
  seed: 1387925762
