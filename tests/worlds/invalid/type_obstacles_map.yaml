# expect: obstacles: expected a list
obstacles: {type: pillar}
vehicles:
  - position: [0, 0, 1]
