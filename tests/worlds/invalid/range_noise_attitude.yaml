# expect: noise.attitude: value 2 out of range
noise: {attitude: 2}
vehicles:
  - position: [0, 0, 1]
