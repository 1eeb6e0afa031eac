# expect: room.size: every side must be at most 1000 m
room: {size: [8, 2000, 4]}
vehicles:
  - position: [0, 0, 1]
