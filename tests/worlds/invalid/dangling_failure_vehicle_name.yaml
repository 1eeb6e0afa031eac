# expect: failures.0.vehicle: no vehicle 'q9'
vehicles:
  - position: [0, 0, 1]
failures:
  - {vehicle: q9, rotor: 1, lambda: 0.5}
