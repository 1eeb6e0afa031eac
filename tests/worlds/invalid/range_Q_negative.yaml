# expect: vehicles.0.controller.Q: LQR state weights must be >= 0
vehicles:
  - controller: {type: baseline, Q: [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, -1]}
