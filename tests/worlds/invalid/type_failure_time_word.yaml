# expect: failures.0.time: expected a number
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotor: 1, lambda: 0.5, time: soon}
