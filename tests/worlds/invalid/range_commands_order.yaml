# expect: vehicles.0.controller.commands.1.time: command steps must be in time order
vehicles:
  - controller:
      commands:
        - {time: 5, position: [0, 0, 2]}
        - {time: 2, position: [0, 0, 1]}
