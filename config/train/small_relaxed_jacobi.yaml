# hood_train: small_relaxed_fresh (latent 32, relaxed starts, the Newton-gap loss, 1-step
# rollouts, 5019 iterations) with the Jacobi-step node feature (network_config.h): each cloth
# node also sees -g / (m / dt^2 + k), the stretch, bending and gravity gradient at the inertial
# guess scaled by a diagonal stiffness bound. Made with
#   hood_train --config config/train/small_relaxed_jacobi.yaml \
#       --output-dir models/small_relaxed_jacobi --fresh
base: small_relaxed_fresh.yaml
network:
  jacobi_step_feature: true
