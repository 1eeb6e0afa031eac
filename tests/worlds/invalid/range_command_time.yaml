# expect: vehicles.0.controller.commands.0.time: value -1 out of range
vehicles:
  - controller:
      commands:
        - {time: -1, position: [0, 0, 2]}
