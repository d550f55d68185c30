name: cape
mesh: package://hood_cloth/data/garments/cape.obj
material: {area_density: 0.35, mu: 40000, lambda: 60000, bending: 0.0002}
pins:
  - {name: shoulders, frame: chest, vertices: [9, 11, 13, 15, 17, 20, 22, 24]}
