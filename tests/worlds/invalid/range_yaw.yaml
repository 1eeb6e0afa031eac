# expect: vehicles.0.yaw: value 20 out of range
vehicles:
  - yaw: 20
