# expect: seed: value -1 out of range
seed: -1
vehicles:
  - position: [0, 0, 1]
