name: steps_02
category: steps
cylindrical: false
source: procedural
sdf: sdf/objects/steps_02.sdf
mass_kg: 0.221943
extent_m:
- 0.1
- 0.076712
- 0.086796
convex_pieces: 3
volume_error: 0.00204
decomposition: coacd
flatness: 1.1315
volume_m3: 0.0004438853
drops:
  n: 100
  seed: 3008498349
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3500000000000002
generator:
  family: steps
  seed: 1215320872
