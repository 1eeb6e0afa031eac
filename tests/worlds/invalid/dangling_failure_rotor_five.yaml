# expect: failures.0.rotor: value 5 out of range [1, 4]
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotor: 5, lambda: 0.5}
