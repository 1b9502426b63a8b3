name: dumbbell_02
category: dumbbell
cylindrical: true
source: procedural
sdf: sdf/objects/dumbbell_02.sdf
mass_kg: 0.020619
extent_m:
- 0.034657
- 0.034657
- 0.1
convex_pieces: 3
volume_error: 0.00027
decomposition: coacd
flatness: 1.0
volume_m3: 4.123849e-05
drops:
  n: 100
  seed: 1782681216
  unstable: 1
  unstable_fraction: 0.01
  settle_s: 2.5
  time_step_s: 0.002
  median_settle_time_s: 0.5000000000000002
generator:
  family: dumbbell
  seed: 1109289763
