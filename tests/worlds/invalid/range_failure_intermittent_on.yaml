# expect: failures.0.intermittent.on: must be between 0 and the period (0.5 s), exclusive, got 0.5
# An intermittent failure in effect for its whole period is a step failure.
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotor: 1, lambda: 0.5, time: 1, intermittent: {period: 0.5, on: 0.5}}
