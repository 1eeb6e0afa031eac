# expect: vehicles.0.yaw: expected a finite number
vehicles:
  - yaw: +.inf
