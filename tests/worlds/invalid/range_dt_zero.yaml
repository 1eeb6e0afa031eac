# expect: dt: value 0 out of range
dt: 0
vehicles:
  - position: [0, 0, 1]
