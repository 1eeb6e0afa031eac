# expect: duration: value -1 out of range
duration: -1
vehicles:
  - position: [0, 0, 1]
