# hood_train: the default training (default.yaml, every key but the network) at half the latent
# size, for the run-time / error benchmark's model sizes (issue 7):
#   hood_train --config config/train/small.yaml --output-dir models/small
# About 1/3 of the default's cost per step (the MLPs' cost goes with latent^2; the graph and the
# loss do not change).
base: default.yaml
network:
  latent_size: 32
