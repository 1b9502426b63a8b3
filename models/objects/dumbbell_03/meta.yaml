name: dumbbell_03
category: dumbbell
cylindrical: true
source: procedural
sdf: sdf/objects/dumbbell_03.sdf
mass_kg: 0.040055
extent_m:
- 0.049267
- 0.049267
- 0.1
convex_pieces: 4
volume_error: 0.00359
decomposition: coacd
flatness: 1.0
volume_m3: 8.011027e-05
drops:
  n: 100
  seed: 4033740524
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5500000000000003
generator:
  family: dumbbell
  seed: 2610764646
