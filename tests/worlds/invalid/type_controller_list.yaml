# expect: vehicles.0.controller: expected a mapping
vehicles:
  - controller: [baseline]
