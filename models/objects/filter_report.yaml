seed: 0
drops_per_object: 100
settle_s: 2.5
time_step_s: 0.002
contact_approximation: sap
max_unstable_fraction: 0.1
max_flatness: 1.5
generated: 75
kept: 69
filtered_flat: 5
filtered_unstable: 0
errors: 1
split_sizes:
  train: 32
  unseen-instance: 7
  unseen-category: 5
  reserve: 25
build_seconds: 2339.1
workers: 2
objects:
- name: box_00
  category: box
  flatness: 1.8024
  convex_pieces: 1
  volume_error: 0.00299
  decomposition: convex
  drops: 0
  unstable_fraction: null
  seconds: 0.06
  status: filtered
  reason: 'flat: extent ratio 1.80 > 1.5'
- name: box_01
  category: box
  flatness: 1.0542
  convex_pieces: 1
  volume_error: 0.00335
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 27.92
  status: kept
  reason: ''
- name: box_02
  category: box
  flatness: 1.2753
  convex_pieces: 1
  volume_error: 0.00692
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 28.59
  status: kept
  reason: ''
- name: box_03
  category: box
  flatness: 1.1623
  convex_pieces: 1
  volume_error: 0.0054
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 35.54
  status: kept
  reason: ''
- name: box_04
  category: box
  flatness: 1.018
  convex_pieces: 1
  volume_error: 0.00469
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 34.42
  status: kept
  reason: ''
- name: cylinder_00
  category: cylinder
  flatness: 1.0
  convex_pieces: 1
  volume_error: 0.0017
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 138.75
  status: kept
  reason: ''
- name: cylinder_01
  category: cylinder
  flatness: 1.0
  convex_pieces: 1
  volume_error: 5.0e-05
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 143.39
  status: kept
  reason: ''
- name: cylinder_02
  category: cylinder
  flatness: 1.0
  convex_pieces: 1
  volume_error: 0.00087
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 113.44
  status: kept
  reason: ''
- name: cylinder_03
  category: cylinder
  flatness: 1.0
  convex_pieces: 1
  volume_error: 0.00056
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 99.42
  status: kept
  reason: ''
- name: cylinder_04
  category: cylinder
  flatness: 1.0
  convex_pieces: 1
  volume_error: 0.00277
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 84.7
  status: kept
  reason: ''
- name: can_00
  category: can
  flatness: 1.0
  convex_pieces: 3
  volume_error: 0.00049
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 100.28
  status: kept
  reason: ''
- name: can_01
  category: can
  flatness: 1.0
  convex_pieces: 4
  volume_error: 0.00415
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.01
  seconds: 121.12
  status: kept
  reason: ''
- name: can_02
  category: can
  flatness: 1.0
  convex_pieces: 4
  volume_error: 1.0e-05
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.01
  seconds: 140.71
  status: kept
  reason: ''
- name: can_03
  category: can
  flatness: 1.0
  convex_pieces: 4
  volume_error: 0.0009
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.06
  seconds: 143.89
  status: kept
  reason: ''
- name: can_04
  category: can
  flatness: 1.0
  convex_pieces: 4
  volume_error: 0.0033
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.01
  seconds: 124.2
  status: kept
  reason: ''
- name: bottle_00
  category: bottle
  flatness: 1.0
  convex_pieces: 2
  volume_error: 0.01074
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 81.28
  status: kept
  reason: ''
- name: bottle_01
  category: bottle
  flatness: 1.0
  convex_pieces: 2
  volume_error: 0.00881
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 66.64
  status: kept
  reason: ''
- name: bottle_02
  category: bottle
  flatness: 1.0
  convex_pieces: 2
  volume_error: 0.00193
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 58.06
  status: kept
  reason: ''
- name: bottle_03
  category: bottle
  flatness: 1.0
  convex_pieces: 2
  volume_error: 0.00745
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 61.06
  status: kept
  reason: ''
- name: bottle_04
  category: bottle
  flatness: 1.0
  convex_pieces: 2
  volume_error: 0.00351
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 57.6
  status: kept
  reason: ''
- name: mug_00
  category: mug
  flatness: 1.1565
  convex_pieces: 12
  volume_error: 0.09772
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 103.06
  status: kept
  reason: ''
- name: mug_01
  category: mug
  flatness: 1.1059
  convex_pieces: 12
  volume_error: 0.08793
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 127.5
  status: kept
  reason: ''
- name: mug_02
  category: mug
  flatness: 1.1514
  convex_pieces: 12
  volume_error: 0.14561
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 145.49
  status: kept
  reason: ''
- name: mug_03
  category: mug
  flatness: 1.1631
  convex_pieces: 12
  volume_error: 0.12173
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 133.08
  status: kept
  reason: ''
- name: mug_04
  category: mug
  flatness: 1.2668
  convex_pieces: 12
  volume_error: 0.14596
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 95.25
  status: kept
  reason: ''
- name: bowl_00
  category: bowl
  flatness: 1.1238
  convex_pieces: 12
  volume_error: 0.08782
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 102.17
  status: kept
  reason: ''
- name: bowl_01
  category: bowl
  flatness: 1.1357
  convex_pieces: 12
  volume_error: 0.08992
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 108.16
  status: kept
  reason: ''
- name: bowl_02
  category: bowl
  flatness: 1.1267
  convex_pieces: 12
  volume_error: 0.11737
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 128.21
  status: kept
  reason: ''
- name: bowl_03
  category: bowl
  flatness: 1.089
  convex_pieces: 12
  volume_error: 0.09876
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 130.07
  status: kept
  reason: ''
- name: bowl_04
  category: bowl
  flatness: 1.3034
  convex_pieces: 12
  volume_error: 0.0874
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 108.64
  status: kept
  reason: ''
- name: frustum_00
  category: frustum
  flatness: 1.0
  convex_pieces: 1
  volume_error: 0.00174
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 46.76
  status: kept
  reason: ''
- name: frustum_01
  category: frustum
  flatness: 1.0
  convex_pieces: 1
  volume_error: 0.00137
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 33.95
  status: kept
  reason: ''
- name: frustum_02
  category: frustum
  flatness: 1.3055
  convex_pieces: 1
  volume_error: 0.00268
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 35.66
  status: kept
  reason: ''
- name: frustum_03
  category: frustum
  flatness: 1.0
  convex_pieces: 1
  volume_error: 0.00283
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 39.14
  status: kept
  reason: ''
- name: frustum_04
  category: frustum
  flatness: 1.004
  convex_pieces: 1
  volume_error: 0.00321
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 36.87
  status: kept
  reason: ''
- name: l_hook_00
  category: l_hook
  flatness: 1.5822
  convex_pieces: 2
  volume_error: 0.0037
  decomposition: coacd
  drops: 0
  unstable_fraction: null
  seconds: 0.79
  status: filtered
  reason: 'flat: extent ratio 1.58 > 1.5'
- name: l_hook_01
  category: l_hook
  flatness: 1.1742
  convex_pieces: 2
  volume_error: 0.00413
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 21.86
  status: kept
  reason: ''
- name: l_hook_02
  category: l_hook
  flatness: 1.2948
  convex_pieces: 3
  volume_error: 0.00566
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 28.38
  status: kept
  reason: ''
- name: l_hook_03
  category: l_hook
  flatness: 1.4081
  convex_pieces: 2
  volume_error: 0.00033
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 20.54
  status: kept
  reason: ''
- name: l_hook_04
  category: l_hook
  flatness: 1.1379
  convex_pieces: 2
  volume_error: 0.00044
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 20.74
  status: kept
  reason: ''
- name: arch_00
  category: arch
  flatness: 1.4699
  convex_pieces: 8
  volume_error: 0.01269
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.02
  seconds: 42.08
  status: kept
  reason: ''
- name: arch_01
  category: arch
  flatness: 1.104
  convex_pieces: 3
  volume_error: 0.00159
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 23.99
  status: kept
  reason: ''
- name: arch_02
  category: arch
  flatness: 1.106
  convex_pieces: 8
  volume_error: 0.01198
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.01
  seconds: 43.81
  status: kept
  reason: ''
- name: arch_03
  category: arch
  flatness: 1.0732
  convex_pieces: 3
  volume_error: 0.00442
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 21.23
  status: kept
  reason: ''
- name: arch_04
  category: arch
  flatness: 1.1881
  convex_pieces: 3
  volume_error: 0.00388
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 33.04
  status: kept
  reason: ''
- name: notched_block_00
  category: notched_block
  status: error
  reason: SceneGraph encountered a non-finite value (e.g., NaN or infinity) on a pose
    input port. It came from the input associated with source id 167984 and name 'plant'.
- name: notched_block_01
  category: notched_block
  flatness: 1.4943
  convex_pieces: 11
  volume_error: 0.00142
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 62.57
  status: kept
  reason: ''
- name: notched_block_02
  category: notched_block
  flatness: 1.3072
  convex_pieces: 3
  volume_error: 9.0e-05
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 37.94
  status: kept
  reason: ''
- name: notched_block_03
  category: notched_block
  flatness: 1.4121
  convex_pieces: 3
  volume_error: 0.00077
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 47.89
  status: kept
  reason: ''
- name: notched_block_04
  category: notched_block
  flatness: 1.0207
  convex_pieces: 5
  volume_error: 0.00228
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 52.9
  status: kept
  reason: ''
- name: pipe_00
  category: pipe
  flatness: 1.0
  convex_pieces: 9
  volume_error: 0.02328
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 106.26
  status: kept
  reason: ''
- name: pipe_01
  category: pipe
  flatness: 1.0
  convex_pieces: 12
  volume_error: 0.02848
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.03
  seconds: 111.18
  status: kept
  reason: ''
- name: pipe_02
  category: pipe
  flatness: 1.0
  convex_pieces: 12
  volume_error: 0.02705
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 84.91
  status: kept
  reason: ''
- name: pipe_03
  category: pipe
  flatness: 1.0
  convex_pieces: 12
  volume_error: 0.01664
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 79.69
  status: kept
  reason: ''
- name: pipe_04
  category: pipe
  flatness: 1.323
  convex_pieces: 12
  volume_error: 0.01566
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 68.38
  status: kept
  reason: ''
- name: prism_00
  category: prism
  flatness: 1.1547
  convex_pieces: 1
  volume_error: 0.00065
  decomposition: convex
  drops: 100
  unstable_fraction: 0.03
  seconds: 16.7
  status: kept
  reason: ''
- name: prism_01
  category: prism
  flatness: 1.1547
  convex_pieces: 1
  volume_error: 0.00098
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 23.94
  status: kept
  reason: ''
- name: prism_02
  category: prism
  flatness: 1.0515
  convex_pieces: 1
  volume_error: 0.00462
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 21.86
  status: kept
  reason: ''
- name: prism_03
  category: prism
  flatness: 1.0515
  convex_pieces: 1
  volume_error: 0.00023
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 23.64
  status: kept
  reason: ''
- name: prism_04
  category: prism
  flatness: 1.0
  convex_pieces: 1
  volume_error: 0.00129
  decomposition: convex
  drops: 100
  unstable_fraction: 0.0
  seconds: 27.96
  status: kept
  reason: ''
- name: t_shape_00
  category: t_shape
  flatness: 1.3322
  convex_pieces: 3
  volume_error: 0.00117
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.01
  seconds: 36.2
  status: kept
  reason: ''
- name: t_shape_01
  category: t_shape
  flatness: 1.4832
  convex_pieces: 3
  volume_error: 0.00239
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.01
  seconds: 38.75
  status: kept
  reason: ''
- name: t_shape_02
  category: t_shape
  flatness: 1.7097
  convex_pieces: 2
  volume_error: 0.00103
  decomposition: coacd
  drops: 0
  unstable_fraction: null
  seconds: 1.61
  status: filtered
  reason: 'flat: extent ratio 1.71 > 1.5'
- name: t_shape_03
  category: t_shape
  flatness: 1.6048
  convex_pieces: 3
  volume_error: 0.00036
  decomposition: coacd
  drops: 0
  unstable_fraction: null
  seconds: 1.6
  status: filtered
  reason: 'flat: extent ratio 1.60 > 1.5'
- name: t_shape_04
  category: t_shape
  flatness: 1.8669
  convex_pieces: 3
  volume_error: 0.0024
  decomposition: coacd
  drops: 0
  unstable_fraction: null
  seconds: 1.38
  status: filtered
  reason: 'flat: extent ratio 1.87 > 1.5'
- name: dumbbell_00
  category: dumbbell
  flatness: 1.0
  convex_pieces: 4
  volume_error: 0.00091
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 58.28
  status: kept
  reason: ''
- name: dumbbell_01
  category: dumbbell
  flatness: 1.0
  convex_pieces: 3
  volume_error: 0.00353
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 59.85
  status: kept
  reason: ''
- name: dumbbell_02
  category: dumbbell
  flatness: 1.0
  convex_pieces: 3
  volume_error: 0.00027
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 77.96
  status: kept
  reason: ''
- name: dumbbell_03
  category: dumbbell
  flatness: 1.0
  convex_pieces: 4
  volume_error: 0.00359
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 79.6
  status: kept
  reason: ''
- name: dumbbell_04
  category: dumbbell
  flatness: 1.0
  convex_pieces: 4
  volume_error: 0.00381
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 65.02
  status: kept
  reason: ''
- name: steps_00
  category: steps
  flatness: 1.0234
  convex_pieces: 3
  volume_error: 0.00491
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.01
  seconds: 26.59
  status: kept
  reason: ''
- name: steps_01
  category: steps
  flatness: 1.4471
  convex_pieces: 2
  volume_error: 0.00546
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 23.85
  status: kept
  reason: ''
- name: steps_02
  category: steps
  flatness: 1.1315
  convex_pieces: 3
  volume_error: 0.00204
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 21.75
  status: kept
  reason: ''
- name: steps_03
  category: steps
  flatness: 1.2681
  convex_pieces: 2
  volume_error: 0.00222
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 21.62
  status: kept
  reason: ''
- name: steps_04
  category: steps
  flatness: 1.3708
  convex_pieces: 2
  volume_error: 0.00433
  decomposition: coacd
  drops: 100
  unstable_fraction: 0.0
  seconds: 14.64
  status: kept
  reason: ''
