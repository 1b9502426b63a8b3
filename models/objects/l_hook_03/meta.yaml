name: l_hook_03
category: l_hook
cylindrical: false
source: procedural
sdf: sdf/objects/l_hook_03.sdf
mass_kg: 0.072278
extent_m:
- 0.057177
- 0.040605
- 0.1
convex_pieces: 2
volume_error: 0.00033
decomposition: coacd
flatness: 1.4081
volume_m3: 0.0001445564
drops:
  n: 100
  seed: 3156809851
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.2500000000000001
generator:
  family: l_hook
  seed: 1693718029
