# A training run small enough for a rostest (seconds): the cape, a tiny network, the procedural
# motions replaced by two of the bundled bags.
network: {latent_size: 8, mlp_hidden_layers: 1, schedule: "f,c0|d:c0,c1|u:f,c0"}
data:
  garments: [cape]
  train_motions: [package://hood_cloth/data/motions/train/bow.bag]
  held_out_motions: [package://hood_cloth/data/motions/held_out/fast_swing.bag]
training:
  iterations: 100
  batch_size: 1
  warmup_iterations: 2
  learning_rate: 2.0e-3
  threads: 1
  checkpoint_every: 1000
  log_every: 1
  plot_every: 1000
  rollout: {increase_every: 1000, max_steps: 2}
  collision_weight: {ramp_start: 0, ramp_iterations: 1}
