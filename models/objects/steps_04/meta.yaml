name: steps_04
category: steps
cylindrical: false
source: procedural
sdf: sdf/objects/steps_04.sdf
mass_kg: 0.14472
extent_m:
- 0.1
- 0.072712
- 0.053042
convex_pieces: 2
volume_error: 0.00433
decomposition: coacd
flatness: 1.3708
volume_m3: 0.0002894402
drops:
  n: 100
  seed: 10696831
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.4500000000000003
generator:
  family: steps
  seed: 2150717801
