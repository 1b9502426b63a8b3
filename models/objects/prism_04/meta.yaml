name: prism_04
category: prism
cylindrical: false
source: procedural
sdf: sdf/objects/prism_04.sdf
mass_kg: 0.111856
extent_m:
- 0.056247
- 0.056247
- 0.1
convex_pieces: 1
volume_error: 0.00129
decomposition: convex
flatness: 1.0
volume_m3: 0.0002237114
drops:
  n: 100
  seed: 358014642
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5000000000000002
generator:
  family: prism
  seed: 2463767882
