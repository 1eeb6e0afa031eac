# expect: duration: expected a number, got '1e999'
duration: 1e999
vehicles:
  - position: [0, 0, 1]
