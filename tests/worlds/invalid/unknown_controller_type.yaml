# expect: vehicles.0.controller.type: unknown controller 'lqg'
vehicles:
  - controller: {type: lqg}
