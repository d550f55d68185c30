# hood_train: models/default_relaxed_jacobi_3_8000 continued to 9000 with the same 3-step
# rollouts and a ceiling on the Newton-gap divisor (training.loss_gap_ceiling, 0.1 J, about the
# skirt's median gap): every relaxed model lets the thigh through the skirt in the stress suite,
# and a step whose gap is a body pushing into the garment counts there only as its r, which a
# penetration of half the coasting depth already brings to 0.1. Capped, such steps weigh in
# proportion to their gap, as under the energy loss of the shipped model, which never lets it
# through:
#   mkdir -p models/default_relaxed_jacobi_3_ceiling
#   cp models/default_relaxed_jacobi_3_8000/checkpoint.safetensors \
#       models/default_relaxed_jacobi_3_8000/log.csv models/default_relaxed_jacobi_3_ceiling/
#   hood_train --config config/train/default_relaxed_jacobi_3_ceiling.yaml \
#       --output-dir models/default_relaxed_jacobi_3_ceiling
base: default_relaxed_jacobi_3_8000.yaml
training:
  iterations: 9000
  loss_gap_ceiling: 0.1
