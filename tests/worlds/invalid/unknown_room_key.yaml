# expect: room.sizee: unknown key
room: {sizee: [8, 8, 4]}
vehicles:
  - position: [0, 0, 1]
