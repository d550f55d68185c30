# hood_train: the small network (small.yaml) continued with relaxed starts and the loss scaled
# by each step's Newton gap (issue 4; bench/results/training_probes/README.md shows why):
#   mkdir -p models/small_relaxed
#   cp models/small/checkpoint.safetensors models/small_relaxed/
#   hood_train --config config/train/small_relaxed.yaml --output-dir models/small_relaxed
# It resumes models/small at its iteration 5019 and runs to 6000.
base: small.yaml
data:
  # Half the sequences start from a frame of one of 8 Newton rollouts (random training
  # garment, motion and material, released at rest at frame 0, 40 frames), built at start-up
  relaxed_start_probability: 0.5
  relaxed_trajectories: 8
  relaxed_frames: 40
training:
  iterations: 6000
  threads: 1                    # the other core ran the stress suite
  loss_scale: newton_gap        # each step's loss over E(coast) - E(one Newton iteration)
