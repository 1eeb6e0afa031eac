# expect: vehicles.0: expected a mapping
vehicles:
  - q1
