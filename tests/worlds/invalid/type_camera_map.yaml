# expect: camera: expected a string
camera: {type: birdseye}
vehicles:
  - position: [0, 0, 1]
