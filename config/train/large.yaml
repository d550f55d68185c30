# hood_train: the default training (default.yaml, every key but the network) at twice the latent
# size, HOOD's 128, for the run-time / error benchmark's model sizes (issue 7):
#   hood_train --config config/train/large.yaml --output-dir models/large
# About 3x the default's cost per step on this VM (measured: 1.5 s against 0.5 s per 1-step
# iteration, each beside other work; the MLPs' cost goes with latent^2, the graph and the loss's
# do not change).
base: default.yaml
network:
  latent_size: 128
