# expect: vehicles.0.controller.tuning.apc.gamma_c: value -1 out of range
vehicles:
  - controller: {type: baseline, tuning: {apc: {gamma_c: -1}}}
