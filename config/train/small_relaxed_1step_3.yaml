# hood_train: models/small_relaxed_1step (1-step rollouts to iteration 6000) continued to 7000
# with 3-step rollouts, for the rollouts' stability:
#   mkdir -p models/small_relaxed_1step_3
#   cp models/small_relaxed_1step/checkpoint.safetensors models/small_relaxed_1step/log.csv \
#       models/small_relaxed_1step_3/
#   hood_train --config config/train/small_relaxed_1step_3.yaml \
#       --output-dir models/small_relaxed_1step_3
base: small_relaxed_1step.yaml
training:
  iterations: 7000
  rollout:
    increase_every: 1000        # 3 steps from iteration 2000 on, so throughout this run
    max_steps: 3
