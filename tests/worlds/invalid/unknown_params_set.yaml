# expect: vehicles.0.params: unknown parameter set
vehicles:
  - params: crazyflie
