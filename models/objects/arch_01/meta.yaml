name: arch_01
category: arch
cylindrical: false
source: procedural
sdf: sdf/objects/arch_01.sdf
mass_kg: 0.153252
extent_m:
- 0.1
- 0.058987
- 0.065122
convex_pieces: 3
volume_error: 0.00159
decomposition: coacd
flatness: 1.104
volume_m3: 0.0003065046
drops:
  n: 100
  seed: 3546918753
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3500000000000002
generator:
  family: arch
  seed: 1556880329
