# expect: failures.0.intermittent: expected a mapping {period: P, on: T} (seconds)
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotor: 1, lambda: 0.5, time: 1, intermittent: 0.5}
