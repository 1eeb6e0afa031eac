# expect: vehicles.0.position: vehicle 'q1' at [1.3, 0, 1] starts inside pillar 'p1'
obstacles:
  - {type: pillar, name: p1, position: [1, 0, 0], radius: 0.15, height: 3}
vehicles:
  - position: [1.3, 0, 1]
