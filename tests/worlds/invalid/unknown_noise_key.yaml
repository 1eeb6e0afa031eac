# expect: noise.pos: unknown key
noise: {pos: 0.01}
vehicles:
  - position: [0, 0, 1]
