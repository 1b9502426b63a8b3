name: prism_03
category: prism
cylindrical: false
source: procedural
sdf: sdf/objects/prism_03.sdf
mass_kg: 0.170991
extent_m:
- 0.072138
- 0.068608
- 0.1
convex_pieces: 1
volume_error: 0.00023
decomposition: convex
flatness: 1.0515
volume_m3: 0.000341983
drops:
  n: 100
  seed: 3477963032
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.40000000000000024
generator:
  family: prism
  seed: 625625566
