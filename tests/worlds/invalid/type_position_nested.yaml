# expect: vehicles.0.position.0: expected a number
vehicles:
  - position: [[0], 0, 1]
