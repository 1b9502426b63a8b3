name: steps_00
category: steps
cylindrical: false
source: procedural
sdf: sdf/objects/steps_00.sdf
mass_kg: 0.102292
extent_m:
- 0.1
- 0.05476
- 0.05604
convex_pieces: 3
volume_error: 0.00491
decomposition: coacd
flatness: 1.0234
volume_m3: 0.000204585
drops:
  n: 100
  seed: 3019817973
  unstable: 1
  unstable_fraction: 0.01
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3500000000000002
generator:
  family: steps
  seed: 2911527299
