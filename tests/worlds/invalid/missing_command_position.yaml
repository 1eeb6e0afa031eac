# expect: vehicles.0.controller.commands.0: position is required
vehicles:
  - controller:
      commands:
        - {time: 1}
