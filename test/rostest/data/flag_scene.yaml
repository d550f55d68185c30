# The rostest arm with its flag only (no gripper frames): for the output-rate test, whose input
# is a fixed joint state at 30 Hz.
name: rostest_flag
dt: 0.0333333333333333
body:
  type: urdf
  urdf: arm.urdf
  root_frame: base
  world_frame: world
garments:
  - name: flag
    mesh: flag.obj
    pins:  # the top row, as load_mesh orders the vertices (see scene.yaml)
      - {name: top, frame: arm, vertices: [0, 1, 4, 6, 8, 10]}
