name: cpu-small
network:
  backbone:
    sa1_ratio: 0.25
    sa1_radius: 0.25
    sa1_mlp:
    - 16
    - 32
    sa2_ratio: 0.25
    sa2_radius: 0.5
    sa2_mlp:
    - 32
    - 64
    global_mlp:
    - 64
    - 128
    fp3_mlp:
    - 64
    fp2_mlp:
    - 64
    fp1_mlp:
    - 64
    max_neighbors: 16
    interp_k: 3
  critic_mlp:
  - 64
  - 64
  actor_mlp:
  - 64
  actor_map: true
  precision: fp32
  point_features: segmentation
obs:
  num_object_points: 32
  num_background_points: 32
  goal_encoding: flow
  input: points
algo:
  gamma: 0.99
  tau: 0.005
  lr: 0.001
  batch_size: 64
  critic_updates_per_step: 2.0
  policy_delay: 4
  initial_steps: 1000
  beta: 0.1
  epsilon: 0.1
  exploration_noise: 0.1
  target_noise: 0.2
  target_noise_clip: 0.5
  q_clamp:
  - -20.0
  - 0.0
  reward_scale: 10.0
  location_policy: softmax
  contact_mode: point
  ee_distance_weight: 0.0
  target_update_every: 0
  grad_clip: 0.0
train:
  total_steps: 200000
  num_workers: 2
  buffer_size: 100000
  eval_every: 1000
  eval_episodes: 20
  checkpoint_every: 1000
  log_every: 100
  save_buffer: true
  torch_threads: 1
  overlap_collection: false
  compile: false
action:
  primitives:
  - push
  contact: point
  motion: 3d
  contact_offset: false
format_version: 1
