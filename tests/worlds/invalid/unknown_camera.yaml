# expect: camera: unknown camera 'fisheye'
camera: fisheye
vehicles:
  - position: [0, 0, 1]
