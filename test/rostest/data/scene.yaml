# A small scene for the cloth_node rostests: a two-link arm (URDF) with a flag pinned along its
# top edge to the arm link, and a towel held at its top corners by two gripper frames on tf.
# Vertex indices are as load_mesh orders the OBJ's vertices (assimp: by first use in the faces,
# not the file's order): towel 0 and 12 are its top corners, flag 0 1 4 6 8 10 its top row.
name: rostest
dt: 0.0333333333333333
body:
  type: urdf
  urdf: arm.urdf
  root_frame: base
  world_frame: world
  joint_states_topic: /joint_states
frames:
  - {name: gripper_left, rest_pose: {xyz: [0.6, 0.2, 1.4]}}
  - {name: gripper_right, rest_pose: {xyz: [0.6, -0.2, 1.4]}}
garments:
  - name: flag
    mesh: flag.obj
    material: {area_density: 0.2, mu: 23600, lambda: 44400, bending: 3.9626e-5}
    pins:
      - {name: top, frame: arm, vertices: [0, 1, 4, 6, 8, 10]}
  - name: towel
    mesh: towel.obj
    pins:
      - {name: left_corner, frame: gripper_left, vertices: [0]}
      - {name: right_corner, frame: gripper_right, vertices: [12]}
solver: {type: newton, max_iterations: 50, relative_tolerance: 1.0e-6}
