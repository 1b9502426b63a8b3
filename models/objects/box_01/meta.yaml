name: box_01
category: box
cylindrical: false
source: procedural
sdf: sdf/objects/box_01.sdf
mass_kg: 0.24929
extent_m:
- 0.1
- 0.06877
- 0.0725
convex_pieces: 1
volume_error: 0.00335
decomposition: convex
flatness: 1.0542
volume_m3: 0.0004985799
drops:
  n: 100
  seed: 3340134864
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3500000000000002
generator:
  family: box
  seed: 3317235285
