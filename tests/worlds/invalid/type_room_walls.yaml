# expect: room.walls: expected true or false
room: {walls: maybe}
vehicles:
  - position: [0, 0, 1]
