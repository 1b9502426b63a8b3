name: can_03
category: can
cylindrical: true
source: procedural
sdf: sdf/objects/can_03.sdf
mass_kg: 0.161777
extent_m:
- 0.068345
- 0.068345
- 0.1
convex_pieces: 4
volume_error: 0.0009
decomposition: coacd
flatness: 1.0
volume_m3: 0.0003235541
drops:
  n: 100
  seed: 3898271682
  unstable: 9
  unstable_fraction: 0.09
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.6500000000000004
generator:
  family: can
  seed: 2837061871
