# expect: room.size: expected a list of 3 numbers
room: {size: 8}
vehicles:
  - position: [0, 0, 1]
