# expect: vehicles.0.controller.gain_scale: value -1 out of range
vehicles:
  - controller: {type: mrac, gain_scale: -1}
