# The towel held at two corners by gripper frames that wave and shake it (no body).
name: towel_dt120
dt: 0.00833333333333333
body: {type: none, world_frame: world}
frames:
  - {name: gripper_left, rest_pose: {xyz: [1.0, 0.25, 1.3]}}
  - {name: gripper_right, rest_pose: {xyz: [1.0, -0.25, 1.3]}}
frames_motion: package://hood_cloth/data/motions/towel_grippers.bag
garments:
  - file: package://hood_cloth/data/garments/towel.yaml
solver: {type: newton, max_iterations: 50, relative_tolerance: 1.0e-6, max_substeps: 1}
