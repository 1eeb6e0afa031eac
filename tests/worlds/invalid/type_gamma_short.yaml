# expect: vehicles.0.controller.gamma: expected a list of 21 numbers
vehicles:
  - controller: {type: mrac, gamma: [1, 2, 3, 4, 5]}
