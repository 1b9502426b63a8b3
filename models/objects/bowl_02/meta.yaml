name: bowl_02
category: bowl
cylindrical: true
source: procedural
sdf: sdf/objects/bowl_02.sdf
mass_kg: 0.138156
extent_m:
- 0.1
- 0.1
- 0.087051
convex_pieces: 12
volume_error: 0.11737
decomposition: coacd
flatness: 1.1267
volume_m3: 0.0002763115
drops:
  n: 100
  seed: 3684141250
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5000000000000002
generator:
  family: bowl
  seed: 3508913656
