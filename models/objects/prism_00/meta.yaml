name: prism_00
category: prism
cylindrical: false
source: procedural
sdf: sdf/objects/prism_00.sdf
mass_kg: 0.036108
extent_m:
- 0.040838
- 0.035367
- 0.1
convex_pieces: 1
volume_error: 0.00065
decomposition: convex
flatness: 1.1547
volume_m3: 7.221578e-05
drops:
  n: 100
  seed: 3121772807
  unstable: 4
  unstable_fraction: 0.04
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.3750000000000002
generator:
  family: prism
  seed: 3269583209
