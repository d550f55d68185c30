# hood_train: default_relaxed.yaml (relaxed starts, the Newton-gap loss, 1-step rollouts, 5019
# iterations) at HOOD's latent size 128, the larger of issue 7's sizes on that recipe:
#   hood_train --config config/train/large_relaxed.yaml \
#       --output-dir models/large_relaxed --fresh
# (resume: the same command without --fresh)
base: default_relaxed.yaml
network:
  latent_size: 128
