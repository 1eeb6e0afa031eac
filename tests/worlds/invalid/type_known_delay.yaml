# expect: vehicles.0.controller.known_delay: expected true or false
vehicles:
  - controller: {type: tdr, known_delay: perhaps}
