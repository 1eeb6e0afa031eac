# expect: failures.0.rotor: value 0 out of range [1, 4]
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotor: 0, lambda: 0.5}
