base: overfit_relaxed_gap_2000.yaml
# Every sequence (and relaxed rollout) takes the cape's own material, the one hood_eval uses
# (to 1e-4: the ranges must not be empty).
material_range:
  area_density_min: 0.35
  area_density_max: 0.350035
  mu_min: 40000
  mu_max: 40004
  lambda_min: 60000
  lambda_max: 60006
  bending_min: 2.0e-4
  bending_max: 2.00002e-4
