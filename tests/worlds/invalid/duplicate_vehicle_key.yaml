# expect: vehicles.0.mass: duplicate key 'mass'
vehicles:
  - {mass: 0.5, mass: 0.6}
