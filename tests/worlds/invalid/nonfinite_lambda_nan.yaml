# expect: failures.0.lambda: expected a finite number
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotor: 1, lambda: .nan}
