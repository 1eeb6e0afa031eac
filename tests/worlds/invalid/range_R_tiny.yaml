# expect: vehicles.0.controller: solve_
vehicles:
  - controller: {type: mrac, R: [1e-300, 1, 1, 1]}
