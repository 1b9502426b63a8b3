name: bowl_04
category: bowl
cylindrical: true
source: procedural
sdf: sdf/objects/bowl_04.sdf
mass_kg: 0.107561
extent_m:
- 0.1
- 0.1
- 0.075248
convex_pieces: 12
volume_error: 0.0874
decomposition: coacd
flatness: 1.3034
volume_m3: 0.0002151213
drops:
  n: 100
  seed: 3093364626
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5250000000000002
generator:
  family: bowl
  seed: 1877033296
