# expect: failures.0.phase: a failure at a formation phase needs a formation
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotor: 1, lambda: 0.5, phase: 1}
