# expect: seed: expected an integer
seed: lucky
vehicles:
  - position: [0, 0, 1]
