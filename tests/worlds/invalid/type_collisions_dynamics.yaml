# expect: collisions.dynamics: expected true or false
vehicles:
  - position: [0, 0, 1]
collisions: {dynamics: sometimes}
