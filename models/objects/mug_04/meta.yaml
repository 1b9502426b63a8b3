name: mug_04
category: mug
cylindrical: false
source: procedural
sdf: sdf/objects/mug_04.sdf
mass_kg: 0.056646
extent_m:
- 0.1
- 0.05911
- 0.073439
convex_pieces: 12
volume_error: 0.14596
decomposition: coacd
flatness: 1.2668
volume_m3: 0.0001132919
drops:
  n: 100
  seed: 3182610521
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5000000000000002
generator:
  family: mug
  seed: 1715944881
