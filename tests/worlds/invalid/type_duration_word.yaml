# expect: duration: expected a number, got 'long'
duration: long
vehicles:
  - position: [0, 0, 1]
