# expect: vehicles.0.controller.tuning.lqr: unknown key
vehicles:
  - controller: {type: mrac, tuning: {lqr: {gain_scale: 1}}}
