# expect: vehicles.0.mass: expected a finite number
vehicles:
  - mass: .NaN
