# expect: vehicles.0.controller.tuning.bgf.gain_scale:
vehicles:
  - controller: {type: mrac, tuning: {bgf: {gain_scale: [1, 2]}}}
