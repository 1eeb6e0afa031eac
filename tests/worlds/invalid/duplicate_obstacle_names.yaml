# expect: obstacles.1.name: duplicate obstacle name 'p'
obstacles:
  - {name: p, position: [2, 2, 0]}
  - {name: p, position: [-2, 2, 0]}
vehicles:
  - position: [0, 0, 1]
