# expect: obstacles.0.position: box 'crate' of 1 x 1 m at [3.8, 0] does not fit inside the 8 x 8 m room
obstacles:
  - {type: box, name: crate, position: [3.8, 0, 0.5], size: [1, 1, 1]}
vehicles:
  - position: [0, 0, 1]
