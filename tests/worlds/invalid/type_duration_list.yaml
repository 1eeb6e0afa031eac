# expect: duration: expected a number
duration: [1]
vehicles:
  - position: [0, 0, 1]
