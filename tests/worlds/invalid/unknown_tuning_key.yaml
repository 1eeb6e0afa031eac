# expect: vehicles.0.controller.tuning.mrac.bogus: unknown key
vehicles:
  - controller: {type: mrac, tuning: {mrac: {bogus: 1}}}
