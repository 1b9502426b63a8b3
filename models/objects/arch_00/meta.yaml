name: arch_00
category: arch
cylindrical: false
source: procedural
sdf: sdf/objects/arch_00.sdf
mass_kg: 0.127274
extent_m:
- 0.1
- 0.075364
- 0.051271
convex_pieces: 8
volume_error: 0.01269
decomposition: coacd
flatness: 1.4699
volume_m3: 0.0002545471
drops:
  n: 100
  seed: 1236819798
  unstable: 2
  unstable_fraction: 0.02
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3750000000000002
generator:
  family: arch
  seed: 2012181747
