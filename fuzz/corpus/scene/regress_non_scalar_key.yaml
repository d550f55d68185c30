garments:
  - {name: g, mesh: ../../data/garments/towel.obj}
frames:
  - {name: f, rest_pose: {[0, 0, 1]: 1}}
