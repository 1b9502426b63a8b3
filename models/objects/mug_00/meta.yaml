name: mug_00
category: mug
cylindrical: false
source: procedural
sdf: sdf/objects/mug_00.sdf
mass_kg: 0.057407
extent_m:
- 0.1
- 0.059368
- 0.06865
convex_pieces: 12
volume_error: 0.09772
decomposition: coacd
flatness: 1.1565
volume_m3: 0.0001148139
drops:
  n: 100
  seed: 1735430462
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5500000000000003
generator:
  family: mug
  seed: 53917133
