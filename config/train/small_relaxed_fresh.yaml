# hood_train: the small network (latent 32) trained from scratch with relaxed starts, the
# Newton-gap loss and 1-step rollouts, for the 5019 iterations the other sizes ran:
#   hood_train --config config/train/small_relaxed_fresh.yaml \
#       --output-dir models/small_relaxed_fresh --fresh
base: small_relaxed_1step.yaml
training:
  iterations: 5019
