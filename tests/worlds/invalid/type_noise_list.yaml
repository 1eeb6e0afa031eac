# expect: noise.position: expected a number
vehicles:
  - position: [0, 0, 1]
noise: {position: [0.001]}
