# expect: vehicles.0.controller.gain: unknown key
vehicles:
  - controller: {type: mrac, gain: 2}
