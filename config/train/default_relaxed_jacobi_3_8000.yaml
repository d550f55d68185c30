# hood_train: models/default_relaxed_jacobi_3_long (3-step rollouts to iteration 7000) continued
# to 8000 with the same 3-step rollouts (learning rate 2.5e-5, its schedule), to see whether the
# held-out cape's one-step error and rollouts keep improving:
#   mkdir -p models/default_relaxed_jacobi_3_8000
#   cp models/default_relaxed_jacobi_3_long/checkpoint.safetensors \
#       models/default_relaxed_jacobi_3_long/log.csv models/default_relaxed_jacobi_3_8000/
#   hood_train --config config/train/default_relaxed_jacobi_3_8000.yaml \
#       --output-dir models/default_relaxed_jacobi_3_8000
base: default_relaxed_jacobi_3_long.yaml
training:
  iterations: 8000
