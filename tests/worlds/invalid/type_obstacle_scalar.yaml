# expect: obstacles.0: expected a mapping
obstacles:
  - pillar
vehicles:
  - position: [0, 0, 1]
