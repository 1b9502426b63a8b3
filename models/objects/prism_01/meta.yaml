name: prism_01
category: prism
cylindrical: false
source: procedural
sdf: sdf/objects/prism_01.sdf
mass_kg: 0.124266
extent_m:
- 0.05357
- 0.061858
- 0.1
convex_pieces: 1
volume_error: 0.00098
decomposition: convex
flatness: 1.1547
volume_m3: 0.0002485314
drops:
  n: 100
  seed: 1342624904
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.40000000000000024
generator:
  family: prism
  seed: 2669967446
