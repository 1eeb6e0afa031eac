# expect: vehicles.0.controller: solve_care
vehicles:
  - {mass: 1e-300, controller: {type: baseline}}
