# expect: room.walls: duplicate key 'walls'
room:
  walls: true
  walls: false
vehicles:
  - position: [0, 0, 1]
