# effective configuration of this run (hood_train)
network:
  latent_size: 64
  mlp_hidden_layers: 2
  num_coarse_levels: 2
  schedule: f,c0|d:c0,c1|d:c1|c1|u:c0,c1|u:f,c0|f,c0
  node_type_embedding_size: 9
  level_embedding_size: 4
  body_edge_radius: 0.029999999999999999
  jacobi_step_feature: true
material_range:
  area_density_min: 0.043400000000000001
  area_density_max: 0.69999999999999996
  mu_min: 15909
  mu_max: 63636
  lambda_min: 3535
  lambda_max: 93334
  bending_min: 6.3699999999999995e-08
  bending_max: 0.00131
physics:
  thickness: 0.00046999999999999999
  gravity: 9.8100000000000005
  collision_eps: 0.002
  friction_mu: 0.5
  friction_radius: 0.002
  friction_smoothing: 0.0001
  contact_search_radius: 0.050000000000000003
data:
  garments: [skirt, tube_top, towel]
  train_motions: [package://hood_cloth/data/motions/train/walk_in_place.bag, package://hood_cloth/data/motions/train/arm_raises.bag, package://hood_cloth/data/motions/train/torso_twist.bag, package://hood_cloth/data/motions/train/bow.bag, package://hood_cloth/data/motions/train/side_stretch.bag, package://hood_cloth/data/motions/train/cmu_131_01_walk.bag]
  held_out_motions: [package://hood_cloth/data/motions/held_out/jumping_jacks.bag, package://hood_cloth/data/motions/held_out/fast_swing.bag, package://hood_cloth/data/motions/held_out/cmu_131_02_walk.bag]
  noise: 0.0030000000000000001
  dt: 0.033333333333333298
  settle_dt: 0.33333333333333298
  settle_probability: 0.5
  moving_starts: true
  rest_start_probability: 0
  relaxed_start_probability: 0.5
  relaxed_trajectories: 8
  relaxed_frames: 40
  network_start_probability: 0
  network_start_max_steps: 8
  skinning_neighbors: 8
  skinning_smoothing: 150
training:
  iterations: 9000
  batch_size: 2
  seed: 1
  warmup_iterations: 100
  learning_rate: 0.00020000000000000001
  lr_decay_rate: 0.5
  lr_decay_iterations: 2000
  grad_clip: 1
  loss_scale: newton_gap
  loss_gap_floor: 9.9999999999999995e-07
  loss_gap_ceiling: 0.10000000000000001
  threads: 1
  checkpoint_every: 200
  log_every: 10
  plot_every: 200
  rollout:
    increase_every: 1000
    max_steps: 3
  collision_weight:
    start: 5000
    max: 500000
    ramp_start: 1000
    ramp_iterations: 3000
evaluation:
  garments: [cape, skirt]
  rollout_frames: 300
  compare_frames: [1, 10, 30]
  one_step_samples: 20
  refine_iterations: [1]
  refine_contact_rounds: 0
  motions: []
