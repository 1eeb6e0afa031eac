# expect: noise.position: expected a finite number
noise: {position: .nan}
vehicles:
  - position: [0, 0, 1]
