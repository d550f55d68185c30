base: ../../../config/train/small.yaml
data:
  garments: [cape]
  train_motions:
    - package://hood_cloth/data/motions/held_out/jumping_jacks.bag
  held_out_motions:
    - package://hood_cloth/data/motions/held_out/jumping_jacks.bag
  noise: 0.0
  settle_probability: 0.0
  relaxed_start_probability: 1.0
  relaxed_trajectories: 4
  relaxed_frames: 60
training:
  iterations: 2000
  batch_size: 1
  loss_scale: newton_gap
  threads: 1
  warmup_iterations: 20
  checkpoint_every: 100
  plot_every: 100
  rollout:
    increase_every: 400
    max_steps: 5
  collision_weight:
    start: 5.0e+5
    max: 5.0e+5
    ramp_start: 0
    ramp_iterations: 1
evaluation:
  garments: [cape]
  rollout_frames: 10
  compare_frames: [1]
  one_step_samples: 10
