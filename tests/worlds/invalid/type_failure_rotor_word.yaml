# expect: failures.0.rotor: expected an integer
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotor: two, lambda: 0.5}
