# expect: vehicles.0.controller.type: expected a string
vehicles:
  - controller: {type: [mrac]}
