name: arch_04
category: arch
cylindrical: false
source: procedural
sdf: sdf/objects/arch_04.sdf
mass_kg: 0.161484
extent_m:
- 0.1
- 0.070317
- 0.059186
convex_pieces: 3
volume_error: 0.00388
decomposition: coacd
flatness: 1.1881
volume_m3: 0.0003229679
drops:
  n: 100
  seed: 1484838845
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.30000000000000016
generator:
  family: arch
  seed: 2787720665
