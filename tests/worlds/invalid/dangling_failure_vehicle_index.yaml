# expect: failures.0.vehicle: no vehicle '3'
vehicles:
  - position: [0, 0, 1]
failures:
  - {vehicle: 3, rotor: 1, lambda: 0.5}
