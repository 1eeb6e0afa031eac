# expect: vehicles.0.controller.commands.0.when: unknown key
vehicles:
  - controller:
      commands:
        - {when: 1, position: [0, 0, 2]}
