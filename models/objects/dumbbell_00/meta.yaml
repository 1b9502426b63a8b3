name: dumbbell_00
category: dumbbell
cylindrical: true
source: procedural
sdf: sdf/objects/dumbbell_00.sdf
mass_kg: 0.025285
extent_m:
- 0.036365
- 0.036365
- 0.1
convex_pieces: 4
volume_error: 0.00091
decomposition: coacd
flatness: 1.0
volume_m3: 5.05707e-05
drops:
  n: 100
  seed: 2525707706
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.47500000000000026
generator:
  family: dumbbell
  seed: 1684409658
