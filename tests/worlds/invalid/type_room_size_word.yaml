# expect: room.size.1: expected a number
room: {size: [8, wide, 4]}
vehicles:
  - position: [0, 0, 1]
