# cell/testdata/scene.yaml: a scene section in its own file (cell_test).
version: 1
scene:
  - {id: floor, shape: plane}
  - {id: table, shape: box, pose: {xyz: [0.5, 0, 0.36]}, size_m: [1.2, 0.8, 0.72]}
