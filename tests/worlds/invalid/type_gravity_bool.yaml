# expect: gravity: expected a number
gravity: true
vehicles:
  - position: [0, 0, 1]
