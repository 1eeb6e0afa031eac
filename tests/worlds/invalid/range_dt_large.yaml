# expect: dt: value 0.1 out of range
dt: 0.1
vehicles:
  - position: [0, 0, 1]
