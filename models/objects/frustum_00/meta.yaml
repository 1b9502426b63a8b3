name: frustum_00
category: frustum
cylindrical: true
source: procedural
sdf: sdf/objects/frustum_00.sdf
mass_kg: 0.113629
extent_m:
- 0.079911
- 0.079911
- 0.1
convex_pieces: 1
volume_error: 0.00174
decomposition: convex
flatness: 1.0
volume_m3: 0.000227258
drops:
  n: 100
  seed: 2628780106
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.40000000000000024
generator:
  family: frustum
  seed: 3226724236
