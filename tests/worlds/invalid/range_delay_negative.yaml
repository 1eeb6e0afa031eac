# expect: delay: value -0.1 out of range
delay: -0.1
vehicles:
  - position: [0, 0, 1]
