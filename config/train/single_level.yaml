# hood_train: the default training (default.yaml, every key but the network) with no coarse
# levels: the same 7 message-passing steps, all on the garment's own mesh edges (the reference's
# "Fine15" baseline at this project's step count), to show what the hierarchy buys:
#   hood_train --config config/train/single_level.yaml --output-dir models/single_level
# A message crosses one mesh edge per step, 7 edges (about 7 cm on the default garments) in
# all, where the default's two coarse levels carry it several times as far.
base: default.yaml
network:
  num_coarse_levels: 0
  schedule: "f|f|f|f|f|f|f"
