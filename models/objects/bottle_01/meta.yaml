name: bottle_01
category: bottle
cylindrical: true
source: procedural
sdf: sdf/objects/bottle_01.sdf
mass_kg: 0.029892
extent_m:
- 0.033151
- 0.033151
- 0.1
convex_pieces: 2
volume_error: 0.00881
decomposition: coacd
flatness: 1.0
volume_m3: 5.978424e-05
drops:
  n: 100
  seed: 172949644
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5000000000000002
generator:
  family: bottle
  seed: 1880507028
