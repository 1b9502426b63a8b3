name: bowl_01
category: bowl
cylindrical: true
source: procedural
sdf: sdf/objects/bowl_01.sdf
mass_kg: 0.118605
extent_m:
- 0.1
- 0.1
- 0.086358
convex_pieces: 12
volume_error: 0.08992
decomposition: coacd
flatness: 1.1357
volume_m3: 0.0002372096
drops:
  n: 100
  seed: 149688134
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5500000000000003
generator:
  family: bowl
  seed: 1982051579
