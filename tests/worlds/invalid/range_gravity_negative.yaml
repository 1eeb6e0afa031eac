# expect: gravity: value -9.81 out of range
gravity: -9.81
vehicles:
  - position: [0, 0, 1]
