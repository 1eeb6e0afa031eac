# expect: failures.0.ramp: value -1 out of range [0,
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotor: 1, lambda: 0.5, time: 1, ramp: -1}
