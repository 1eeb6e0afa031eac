# expect: obstacles.0.radius: must be > 0
obstacles:
  - {type: pillar, radius: 0}
vehicles:
  - position: [0, 0, 1]
