# hood_train: models/default_relaxed_jacobi (1-step rollouts to iteration 5019) continued to 6000
# with 3-step rollouts, to see whether the Jacobi-step feature changes the trade that
# models/small_relaxed_1step_3 measured (rollouts back out of the body, a worse one-step error):
#   mkdir -p models/default_relaxed_jacobi_3
#   cp models/default_relaxed_jacobi/checkpoint.safetensors models/default_relaxed_jacobi/log.csv \
#       models/default_relaxed_jacobi_3/
#   hood_train --config config/train/default_relaxed_jacobi_3.yaml \
#       --output-dir models/default_relaxed_jacobi_3
base: default_relaxed_jacobi.yaml
training:
  iterations: 6000
  rollout:
    increase_every: 1000        # 3 steps from iteration 2000 on, so throughout this run
    max_steps: 3
