name: can_00
category: can
cylindrical: true
source: procedural
sdf: sdf/objects/can_00.sdf
mass_kg: 0.127003
extent_m:
- 0.059787
- 0.059787
- 0.1
convex_pieces: 3
volume_error: 0.00049
decomposition: coacd
flatness: 1.0
volume_m3: 0.0002540062
drops:
  n: 100
  seed: 3884055042
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5750000000000003
generator:
  family: can
  seed: 2926792190
