# The cape on the mannequin on the CMU walk 131_01 (hood_sim -m), variant E of bench/results/cape_variants, simulated with the Newton reference solver.
name: cape
dt: 0.0333333333333333
body:
  type: urdf
  urdf: package://hood_cloth/data/mannequin/mannequin.urdf
  motion: package://hood_cloth/data/motions/train/walk_in_place.bag
  root_frame: pelvis
  world_frame: world
  rest_root: {xyz: [0, 0, 0.95], rpy: [0, 0, 0]}
garments:
  - file: cape_E.yaml
solver: {type: newton, max_iterations: 50, relative_tolerance: 1.0e-6}
