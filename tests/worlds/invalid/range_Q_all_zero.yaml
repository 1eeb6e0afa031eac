# expect: vehicles.0.controller: solve_care
vehicles:
  - controller: {type: mrac, Q: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]}
