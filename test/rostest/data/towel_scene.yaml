# The rostest towel alone (no URDF body), held at its top corners by two gripper frames on tf:
# driven by tf (body.input tf) or by a body mesh topic (body.input body_mesh; the body's
# topology and rest pose come from the stream's first message). Vertex indices: see scene.yaml.
name: rostest_towel
dt: 0.0333333333333333
body: {type: none, world_frame: world}
frames:
  - {name: gripper_left, rest_pose: {xyz: [0.6, 0.2, 1.4]}}
  - {name: gripper_right, rest_pose: {xyz: [0.6, -0.2, 1.4]}}
garments:
  - name: towel
    mesh: towel.obj
    pins:
      - {name: left_corner, frame: gripper_left, vertices: [0]}
      - {name: right_corner, frame: gripper_right, vertices: [12]}
