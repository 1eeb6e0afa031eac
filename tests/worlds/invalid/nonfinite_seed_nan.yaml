# expect: seed: expected an integer
seed: .nan
vehicles:
  - position: [0, 0, 1]
