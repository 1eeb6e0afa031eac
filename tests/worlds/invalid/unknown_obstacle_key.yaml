# expect: obstacles.0.colour: unknown key
obstacles:
  - {type: box, colour: red}
vehicles:
  - position: [0, 0, 1]
