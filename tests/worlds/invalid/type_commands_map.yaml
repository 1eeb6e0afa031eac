# expect: vehicles.0.controller.commands: expected a list
vehicles:
  - controller: {commands: {time: 1}}
