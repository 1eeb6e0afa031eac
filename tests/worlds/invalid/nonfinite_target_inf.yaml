# expect: vehicles.0.controller.target.0: expected a finite number
vehicles:
  - controller: {target: [.inf, 0, 1]}
