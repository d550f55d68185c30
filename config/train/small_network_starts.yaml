# hood_train: small_relaxed_fresh.yaml (latent 32, relaxed starts, the Newton-gap loss, 1-step
# rollouts, 5019 iterations) with network starts: half the iterations first advance their
# batch by the network itself, without gradient, for 1 to 8 steps, so that it learns from the
# states its own errors lead to (its 300-frame rollouts drift into the body without them):
#   hood_train --config config/train/small_network_starts.yaml \
#       --output-dir models/small_network_starts --fresh
base: small_relaxed_fresh.yaml
data:
  network_start_probability: 0.5
  network_start_max_steps: 8
