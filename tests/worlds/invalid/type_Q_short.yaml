# expect: vehicles.0.controller.Q: expected a list of 16 numbers
vehicles:
  - controller: {type: baseline, Q: [1, 2, 3]}
