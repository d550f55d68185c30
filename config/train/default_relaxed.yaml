# hood_train: the default network (latent 64, 2 coarse levels, 7 steps) trained from scratch
# with the recipe of models/small_relaxed_fresh: half the sequences start from a frame of one of
# 8 converged Newton rollouts released at rest, each step's loss divided by its Newton gap,
# 1-step rollouts, for the 5019 iterations the other sizes ran:
#   hood_train --config config/train/default_relaxed.yaml \
#       --output-dir models/default_relaxed --fresh
base: default.yaml
data:
  relaxed_start_probability: 0.5
  relaxed_trajectories: 8
  relaxed_frames: 40
training:
  iterations: 5019
  threads: 1                    # the other core runs another training
  loss_scale: newton_gap
  rollout:
    max_steps: 1
