# expect: seed: expected an integer
seed: 123456789012345678901234567890
vehicles:
  - position: [0, 0, 1]
