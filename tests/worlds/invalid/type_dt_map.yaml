# expect: dt: expected a number
dt: {value: 0.001}
vehicles:
  - position: [0, 0, 1]
