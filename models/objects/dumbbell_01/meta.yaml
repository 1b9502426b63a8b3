name: dumbbell_01
category: dumbbell
cylindrical: true
source: procedural
sdf: sdf/objects/dumbbell_01.sdf
mass_kg: 0.045779
extent_m:
- 0.04854
- 0.04854
- 0.1
convex_pieces: 3
volume_error: 0.00353
decomposition: coacd
flatness: 1.0
volume_m3: 9.155727e-05
drops:
  n: 100
  seed: 1168699435
  unstable: 0
  unstable_fraction: 0.0
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.40000000000000024
generator:
  family: dumbbell
  seed: 757292114
