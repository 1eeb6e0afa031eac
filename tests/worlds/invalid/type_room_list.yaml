# expect: room: expected a mapping
room: [8, 8, 4]
vehicles:
  - position: [0, 0, 1]
