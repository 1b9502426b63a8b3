name: l_hook_04
category: l_hook
cylindrical: false
source: procedural
sdf: sdf/objects/l_hook_04.sdf
mass_kg: 0.139544
extent_m:
- 0.074917
- 0.065838
- 0.1
convex_pieces: 2
volume_error: 0.00044
decomposition: coacd
flatness: 1.1379
volume_m3: 0.0002790882
drops:
  n: 100
  seed: 2751979152
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.30000000000000016
generator:
  family: l_hook
  seed: 2879875321
