# expect: camera: no vehicle 'nobody' to follow
camera: follow:nobody
vehicles:
  - position: [0, 0, 1]
