# hood_train: default_relaxed (latent 64, relaxed starts, the Newton-gap loss, 1-step rollouts,
# 5019 iterations) with the Jacobi-step node feature of small_relaxed_jacobi:
#   hood_train --config config/train/default_relaxed_jacobi.yaml \
#       --output-dir models/default_relaxed_jacobi --fresh
base: default_relaxed.yaml
network:
  jacobi_step_feature: true
