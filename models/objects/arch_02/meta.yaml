name: arch_02
category: arch
cylindrical: false
source: procedural
sdf: sdf/objects/arch_02.sdf
mass_kg: 0.104215
extent_m:
- 0.1
- 0.057264
- 0.051774
convex_pieces: 8
volume_error: 0.01198
decomposition: coacd
flatness: 1.106
volume_m3: 0.0002084296
drops:
  n: 100
  seed: 2405623190
  unstable: 1
  unstable_fraction: 0.01
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.30000000000000016
generator:
  family: arch
  seed: 4033445658
