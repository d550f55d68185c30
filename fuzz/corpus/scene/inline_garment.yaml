name: inline
dt: 0.02
body:
  type: urdf
  urdf: ../../fuzz/corpus/urdf/all_geometry.urdf
  prefer_collision: false
  root_frame: base
  rest_root: {xyz: [0, 0, 1], rpy: [0, 0, 1.57]}
garments:
  - name: square
    mesh: ../../fuzz/corpus/mesh_files/square.ply
    mesh_scale: 1.0
    material: {area_density: 0.2, mu: 20000, lambda: 40000, bending: 1e-6}
    pins:
      - {name: corner, frame: gripper, vertices: [0, 1]}
frames:
  - {name: gripper, rest_pose: {xyz: [0, 0, 1]}}
physics: {thickness: 0.004, gravity: 9.81, friction_mu: 0.3}
solver: {type: network, weights: ../../fuzz/corpus/safetensors/tiny_model.safetensors, threads: 1}
