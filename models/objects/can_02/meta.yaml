name: can_02
category: can
cylindrical: true
source: procedural
sdf: sdf/objects/can_02.sdf
mass_kg: 0.111235
extent_m:
- 0.057777
- 0.057777
- 0.1
convex_pieces: 4
volume_error: 1.0e-05
decomposition: coacd
flatness: 1.0
volume_m3: 0.0002224708
drops:
  n: 100
  seed: 1681285874
  unstable: 1
  unstable_fraction: 0.01
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5500000000000003
generator:
  family: can
  seed: 3451049856
