# expect: room.size: every side must be > 0
room: {size: [8, 0, 4]}
vehicles:
  - position: [0, 0, 1]
