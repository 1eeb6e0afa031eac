# expect: vehicles.0.mass: expected a number, got 'nan'
vehicles:
  - mass: nan
