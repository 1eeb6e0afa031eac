# expect: seed: expected an integer
seed: 1.5
vehicles:
  - position: [0, 0, 1]
