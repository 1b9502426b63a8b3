name: can_04
category: can
cylindrical: true
source: procedural
sdf: sdf/objects/can_04.sdf
mass_kg: 0.123749
extent_m:
- 0.060849
- 0.060849
- 0.1
convex_pieces: 4
volume_error: 0.0033
decomposition: coacd
flatness: 1.0
volume_m3: 0.0002474989
drops:
  n: 100
  seed: 2964875989
  unstable: 1
  unstable_fraction: 0.01
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5000000000000002
generator:
  family: can
  seed: 2270774891
