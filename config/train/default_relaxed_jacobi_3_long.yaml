# hood_train: models/default_relaxed_jacobi_3 (3-step rollouts from iteration 5019 to 6000)
# continued to 7000 with the same 3-step rollouts (learning rate 2.5e-5 from 6000 on, its
# schedule), to see whether the rollouts keep steadying:
#   mkdir -p models/default_relaxed_jacobi_3_long
#   cp models/default_relaxed_jacobi_3/checkpoint.safetensors models/default_relaxed_jacobi_3/log.csv \
#       models/default_relaxed_jacobi_3_long/
#   hood_train --config config/train/default_relaxed_jacobi_3_long.yaml \
#       --output-dir models/default_relaxed_jacobi_3_long
base: default_relaxed_jacobi_3.yaml
training:
  iterations: 7000
