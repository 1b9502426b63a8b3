name: prism_02
category: prism
cylindrical: false
source: procedural
sdf: sdf/objects/prism_02.sdf
mass_kg: 0.081667
extent_m:
- 0.049854
- 0.047414
- 0.1
convex_pieces: 1
volume_error: 0.00462
decomposition: convex
flatness: 1.0515
volume_m3: 0.0001633335
drops:
  n: 100
  seed: 1417780974
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3500000000000002
generator:
  family: prism
  seed: 3633274259
