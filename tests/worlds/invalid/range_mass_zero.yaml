# expect: vehicles.0.mass: must be > 0 kg
vehicles:
  - mass: 0
