# expect: vehicles.0.position: expected a list of 3 numbers
vehicles:
  - position: here
