# expect: obstacles.0.type: unknown obstacle type 'cone'
obstacles:
  - {type: cone}
vehicles:
  - position: [0, 0, 1]
