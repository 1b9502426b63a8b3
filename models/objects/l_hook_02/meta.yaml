name: l_hook_02
category: l_hook
cylindrical: false
source: procedural
sdf: sdf/objects/l_hook_02.sdf
mass_kg: 0.131287
extent_m:
- 0.07867
- 0.060757
- 0.1
convex_pieces: 3
volume_error: 0.00566
decomposition: coacd
flatness: 1.2948
volume_m3: 0.000262574
drops:
  n: 100
  seed: 3470897851
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3500000000000002
generator:
  family: l_hook
  seed: 1934000403
