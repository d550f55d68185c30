name: cape
mesh: package://hood_cloth/data/garments/cape.obj
material: {area_density: 0.35, mu: 40000, lambda: 60000, bending: 0.0002}
pins:
  - {name: shoulders, frame: chest, vertices: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33]}
