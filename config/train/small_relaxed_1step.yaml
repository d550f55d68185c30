# hood_train: as small_relaxed.yaml (models/small continued from iteration 5019 to 6000 with
# relaxed starts and the Newton-gap loss) but with 1-step rollouts only, which the one-garment
# probes found better (bench/results/training_probes/README.md):
#   mkdir -p models/small_relaxed_1step
#   cp models/small/checkpoint.safetensors models/small/log.csv models/small_relaxed_1step/
#   hood_train --config config/train/small_relaxed_1step.yaml --output-dir models/small_relaxed_1step
base: small_relaxed.yaml
training:
  rollout:
    max_steps: 1
