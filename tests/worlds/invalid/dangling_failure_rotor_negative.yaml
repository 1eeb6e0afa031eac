# expect: failures.0.rotor: value -1 out of range [1, 4]
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotor: -1, lambda: 0.5}
