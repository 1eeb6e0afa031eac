# expect: obstacles.0.size: every side must be > 0
obstacles:
  - {type: box, size: [1, -1, 1]}
vehicles:
  - position: [0, 0, 1]
