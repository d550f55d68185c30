# hood_train: small_relaxed_fresh.yaml (latent 32, relaxed starts, the Newton-gap loss, 1-step
# rollouts) for 20000 iterations, with 16 relaxed rollouts and the learning rate halved every
# 5000 iterations instead of 2000:
#   hood_train --config config/train/small_relaxed_long.yaml \
#       --output-dir models/small_relaxed_long --fresh
# (resume: the same command without --fresh)
base: small_relaxed_fresh.yaml
data:
  relaxed_trajectories: 16
training:
  iterations: 20000
  lr_decay_iterations: 5000
  checkpoint_every: 500
