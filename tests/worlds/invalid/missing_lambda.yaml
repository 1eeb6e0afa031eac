# expect: failures.0: lambda is required
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotor: 1, time: 2}
