# expect: vehicles.0.controller.tuning.tdr.lambda_f:
vehicles:
  - controller: {type: mrac, tuning: {tdr: {lambda_f: .nan}}}
