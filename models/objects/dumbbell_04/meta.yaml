name: dumbbell_04
category: dumbbell
cylindrical: true
source: procedural
sdf: sdf/objects/dumbbell_04.sdf
mass_kg: 0.045656
extent_m:
- 0.046325
- 0.046325
- 0.1
convex_pieces: 4
volume_error: 0.00381
decomposition: coacd
flatness: 1.0
volume_m3: 9.131254e-05
drops:
  n: 100
  seed: 2161157103
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.4500000000000003
generator:
  family: dumbbell
  seed: 137855275
