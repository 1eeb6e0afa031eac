# expect: vehicles.0.mass: expected a number, got 'NaN'
vehicles:
  - mass: NaN
