name: mug_01
category: mug
cylindrical: false
source: procedural
sdf: sdf/objects/mug_01.sdf
mass_kg: 0.062335
extent_m:
- 0.1
- 0.065316
- 0.059034
convex_pieces: 12
volume_error: 0.08793
decomposition: coacd
flatness: 1.1059
volume_m3: 0.0001246698
drops:
  n: 100
  seed: 567601369
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.6750000000000004
generator:
  family: mug
  seed: 809586213
