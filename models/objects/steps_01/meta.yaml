name: steps_01
category: steps
cylindrical: false
source: procedural
sdf: sdf/objects/steps_01.sdf
mass_kg: 0.156339
extent_m:
- 0.1
- 0.077648
- 0.053658
convex_pieces: 2
volume_error: 0.00546
decomposition: coacd
flatness: 1.4471
volume_m3: 0.0003126772
drops:
  n: 100
  seed: 980921681
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.40000000000000024
generator:
  family: steps
  seed: 2943807340
