name: cube
category: cube
cylindrical: false
source: primitive
sdf: sdf/objects/cube.sdf
mass_kg: 0.108
extent_m:
- 0.06
- 0.06
- 0.06
convex_pieces: 1
volume_error: 0.0
decomposition: primitive box
flatness: 1.0
volume_m3: 0.0
drops:
  n: 100
  seed: 2613022947
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.30000000000000016
generator: {}
