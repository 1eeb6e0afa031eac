# expect: vehicles.0.controller.gamma: adaptive gains must be >= 0
vehicles:
  - controller: {type: mrac, gamma: [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, -1]}
