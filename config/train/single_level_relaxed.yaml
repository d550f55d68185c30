# hood_train: default_relaxed.yaml (relaxed starts, the Newton-gap loss, 1-step rollouts, 5019
# iterations) with no coarse levels: the same 7 message-passing steps, all on the garment's own
# mesh edges (single_level.yaml's "Fine" baseline on that recipe):
#   hood_train --config config/train/single_level_relaxed.yaml \
#       --output-dir models/single_level_relaxed --fresh
base: default_relaxed.yaml
network:
  num_coarse_levels: 0
  schedule: "f|f|f|f|f|f|f"
