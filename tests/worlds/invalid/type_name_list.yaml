# expect: name: expected a string
name: [a, b]
vehicles:
  - position: [0, 0, 1]
