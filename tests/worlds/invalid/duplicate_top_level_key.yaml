# expect: duration: duplicate key 'duration'
duration: 1
duration: 2
vehicles:
  - position: [0, 0, 1]
