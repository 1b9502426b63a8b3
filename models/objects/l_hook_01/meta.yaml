name: l_hook_01
category: l_hook
cylindrical: false
source: procedural
sdf: sdf/objects/l_hook_01.sdf
mass_kg: 0.11721
extent_m:
- 0.071038
- 0.060497
- 0.1
convex_pieces: 2
volume_error: 0.00413
decomposition: coacd
flatness: 1.1742
volume_m3: 0.0002344195
drops:
  n: 100
  seed: 1392065063
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3500000000000002
generator:
  family: l_hook
  seed: 3717741562
