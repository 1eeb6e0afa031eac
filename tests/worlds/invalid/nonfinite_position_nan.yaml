# expect: vehicles.0.position.1: expected a finite number
vehicles:
  - position: [0, .nan, 1]
