# expect: gravity: expected a finite number
gravity: -.inf
vehicles:
  - position: [0, 0, 1]
