# expect: vehicles.0.controller.R: LQR input weights must be > 0
vehicles:
  - controller: {type: baseline, R: [1, 0, 1, 1]}
