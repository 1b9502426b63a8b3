name: arch_03
category: arch
cylindrical: false
source: procedural
sdf: sdf/objects/arch_03.sdf
mass_kg: 0.13946
extent_m:
- 0.1
- 0.06563
- 0.061155
convex_pieces: 3
volume_error: 0.00442
decomposition: coacd
flatness: 1.0732
volume_m3: 0.0002789191
drops:
  n: 100
  seed: 3664272141
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3250000000000002
generator:
  family: arch
  seed: 3552500194
