name: steps_03
category: steps
cylindrical: false
source: procedural
sdf: sdf/objects/steps_03.sdf
mass_kg: 0.229708
extent_m:
- 0.1
- 0.069487
- 0.08812
convex_pieces: 2
volume_error: 0.00222
decomposition: coacd
flatness: 1.2681
volume_m3: 0.0004594156
drops:
  n: 100
  seed: 2166914231
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.40000000000000024
generator:
  family: steps
  seed: 3249780001
