# Towel variant A of the physics acceptance analysis (README.md there): the towel scene with the garment of towel_A.yaml.
name: towel_A
dt: 0.0333333333333333
body: {type: none, world_frame: world}
frames:
  - {name: gripper_left, rest_pose: {xyz: [1.0, 0.25, 1.3]}}
  - {name: gripper_right, rest_pose: {xyz: [1.0, -0.25, 1.3]}}
frames_motion: package://hood_cloth/data/motions/towel_grippers.bag
garments:
  - file: towel_A.yaml
solver: {type: newton, max_iterations: 50, relative_tolerance: 1.0e-6}
