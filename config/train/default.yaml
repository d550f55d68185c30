# hood_train: self-supervised HOOD training on the bundled default scene.
#   hood_train --config config/train/default.yaml --output-dir out/train [--iterations N]
# Every key is optional (missing keys keep the defaults shown); unknown keys are errors.
# Units SI (m, s, kg, Pa). See docs/hood-method.md sections 1-5 for what the values mean.
#
# Sized for a 2-core CPU. HOOD's network (latent 128, 15 message-passing steps, batch 1) costs
# here about 4x this one per step; at its size a few hours would buy only a few thousand steps.
# This default keeps HOOD's structure (both coarse levels, the U shape down to c1 and back,
# every edge set, HOOD's MLPs) at latent 64 and 7 steps: measured ~0.6-1.6 s per training step
# for a batch of 2 garments on 2 shared cores, so ~5000 iterations (up to 5 rollout steps each)
# in roughly 3-4 hours. For a GPU run, use latent_size 128 and HOOD's 15-step schedule:
#   "f,c0|f,c0|f,c0|d:c0,c1|c0,c1|c0,c1|d:c1|c1|c1|u:c0,c1|c0,c1|c0,c1|u:f,c0|f,c0|f,c0"

network:
  latent_size: 64
  mlp_hidden_layers: 2          # HOOD: Linear -> ReLU -> Linear -> ReLU -> Linear -> LayerNorm
  num_coarse_levels: 2          # hierarchy levels f, c0, c1
  # The reference's syntax: '|' separates steps, d:/u: go down/up the hierarchy.
  schedule: "f,c0|d:c0,c1|d:c1|c1|u:c0,c1|u:f,c0|f,c0"
  node_type_embedding_size: 9   # HOOD's 24 node features
  level_embedding_size: 4
  body_edge_radius: 0.03        # m
  # Not in HOOD: each cloth node also sees one Jacobi step of the stretch, bending and gravity
  # terms at the inertial guess (3 node features, m; physics/jacobi_step.h), with the physics:
  # section's thickness and gravity. models/small_relaxed_jacobi/README.md measures it.
  jacobi_step_feature: false

# Materials sampled once per sequence (HOOD's ranges); the network's material features are
# mapped to [0, 1] over the same ranges.
material_range:
  area_density_min: 0.0434      # kg/m^2, uniform
  area_density_max: 0.7
  mu_min: 15909                 # Pa, log-uniform
  mu_max: 63636
  lambda_min: 3535              # Pa, uniform
  lambda_max: 93334
  bending_min: 6.37e-8          # N m, log-uniform
  bending_max: 1.31e-3

physics:                        # the incremental potential (physics/material.h PhysicsParams)
  thickness: 4.7e-4
  gravity: 9.81
  collision_eps: 0.002
  friction_mu: 0.5
  friction_radius: 0.002
  friction_smoothing: 1.0e-4
  contact_search_radius: 0.05

data:
  garments: [skirt, tube_top, towel]   # the cape is held out for hood_eval
  # Body-motion bags: the procedural motions of hood_make_scene and the CMU captures converted
  # by hood_bvh_to_bag (data/mocap/README.md). Held-out ones are only used by hood_eval.
  train_motions:
    - package://hood_cloth/data/motions/train/walk_in_place.bag
    - package://hood_cloth/data/motions/train/arm_raises.bag
    - package://hood_cloth/data/motions/train/torso_twist.bag
    - package://hood_cloth/data/motions/train/bow.bag
    - package://hood_cloth/data/motions/train/side_stretch.bag
    - package://hood_cloth/data/motions/train/cmu_131_01_walk.bag
  held_out_motions:
    - package://hood_cloth/data/motions/held_out/jumping_jacks.bag
    - package://hood_cloth/data/motions/held_out/fast_swing.bag
    - package://hood_cloth/data/motions/held_out/cmu_131_02_walk.bag
  noise: 0.003                  # m, Gaussian noise on the initial positions
  dt: 0.0333333333333333        # s, one motion frame
  settle_dt: 0.333333333333333  # s, the settling first step of a sequence
  settle_probability: 0.5       # the rest start from the motion's skinned velocity
  # Non-settling starts follow the motion from their first step (body at t-1, t, t+1, clean
  # skinned velocity, the same noise on both frames) at every rollout length. false: the first
  # step holds the body static, frames get independent noise and longer rollouts always settle
  # (models/default was trained so up to iteration 4073; see its README).
  moving_starts: true
  # The share of moving starts that release the garment at rest (zero velocity, the body
  # moving), as the node and hood_eval start. 0.5 did not help a one-garment probe
  # (bench/results/training_probes/README.md).
  rest_start_probability: 0.0
  # The share of sequences that start from a relaxed garment instead of a skinned one: a frame
  # of one of relaxed_trajectories Newton rollouts (random garment, motion and material,
  # released at rest at frame 0, relaxed_frames frames), built when the trainer starts. Newton
  # only supplies start states; the loss stays the potential. 0: none (nothing is built).
  relaxed_start_probability: 0.0
  relaxed_trajectories: 4
  relaxed_frames: 60
  # The share of iterations whose sequences first advance by the network itself, without
  # gradient, for 1 to network_start_max_steps steps (the same count for the whole batch), so
  # that it learns from the states its own errors lead to. 0: never.
  network_start_probability: 0.0
  network_start_max_steps: 8
  skinning_neighbors: 8         # start states: linear blend skinning onto the posed mannequin,
  skinning_smoothing: 150       # weights smoothed over the garment (training_data.h)

training:
  iterations: 6000
  batch_size: 2                 # sequences per step, concatenated into one graph
  seed: 1
  warmup_iterations: 100        # normaliser statistics, then frozen
  learning_rate: 2.0e-4         # HOOD: 5e-5 over 150k iterations; ours runs far fewer
  lr_decay_rate: 0.5
  lr_decay_iterations: 2000     # HOOD: 50k of 150k
  grad_clip: 1.0
  # energy: each sequence's loss is its incremental potential (HOOD). newton_gap: divided by
  # E(coast) - E(one Newton iteration from coasting) (at least loss_gap_floor J), so each step
  # counts as hood_eval's r - 1 and a garment near rest as much as a stretched one.
  loss_scale: energy
  loss_gap_floor: 1.0e-6
  # newton_gap only: J, the largest gap divided by (0: none); steps with more at stake (a body
  # pushing into the garment) then weigh in proportion to their gap, as under energy.
  loss_gap_ceiling: 0
  threads: 0                    # 0: every core
  checkpoint_every: 200
  log_every: 10
  plot_every: 200
  rollout:
    increase_every: 1000        # HOOD: 5000
    max_steps: 5
  collision_weight:             # J/m^3, linear ramp
    start: 5.0e+3
    max: 5.0e+5
    ramp_start: 1000            # HOOD: 50k over 100k iterations
    ramp_iterations: 3000

evaluation:                     # hood_eval
  garments: [cape, skirt]       # cape: held-out garment; skirt: seen in training
  rollout_frames: 300
  compare_frames: [1, 10, 30]
  one_step_samples: 20
  refine_iterations: [1]        # network_newton_K: K Newton iterations from the network's step
