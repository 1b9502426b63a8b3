name: bowl_03
category: bowl
cylindrical: true
source: procedural
sdf: sdf/objects/bowl_03.sdf
mass_kg: 0.133247
extent_m:
- 0.1
- 0.1
- 0.090061
convex_pieces: 12
volume_error: 0.09876
decomposition: coacd
flatness: 1.089
volume_m3: 0.0002664932
drops:
  n: 100
  seed: 23824134
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.6000000000000003
generator:
  family: bowl
  seed: 3953057255
