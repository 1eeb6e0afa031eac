# expect: room.size.2: expected a finite number
room: {size: [8, 8, .inf]}
vehicles:
  - position: [0, 0, 1]
