# expect: vehicles.0: expected a mapping of vehicle keys
vehicles:
  -
