name: bottle_02
category: bottle
cylindrical: true
source: procedural
sdf: sdf/objects/bottle_02.sdf
mass_kg: 0.054614
extent_m:
- 0.045167
- 0.045167
- 0.1
convex_pieces: 2
volume_error: 0.00193
decomposition: coacd
flatness: 1.0
volume_m3: 0.0001092289
drops:
  n: 100
  seed: 3625706239
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5000000000000002
generator:
  family: bottle
  seed: 1799042770
