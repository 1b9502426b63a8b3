name: cylinder_02
category: cylinder
cylindrical: true
source: procedural
sdf: sdf/objects/cylinder_02.sdf
mass_kg: 0.224891
extent_m:
- 0.075994
- 0.075994
- 0.1
convex_pieces: 1
volume_error: 0.00087
decomposition: convex
flatness: 1.0
volume_m3: 0.000449783
drops:
  n: 100
  seed: 3923302646
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5500000000000003
generator:
  family: cylinder
  seed: 3605833805
