# expect: vehicles.0.controller.lambda_f: must be > 0
vehicles:
  - controller: {type: cmrac, lambda_f: 0}
