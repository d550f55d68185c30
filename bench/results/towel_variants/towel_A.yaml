name: towel
mesh: package://hood_cloth/data/garments/towel.obj
material: {area_density: 0.2, mu: 30000, lambda: 50000, bending: 0.0001}
pins:
  - {name: left_corner, frame: gripper_left, vertices: [0, 1, 2, 3, 4, 5, 75, 76]}
  - {name: right_corner, frame: gripper_right, vertices: [69, 70, 71, 72, 73, 74, 110, 111]}
