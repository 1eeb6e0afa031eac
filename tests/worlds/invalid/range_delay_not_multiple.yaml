# expect: delay: delay 0.0405 s is not a whole multiple
delay: 0.0405
vehicles:
  - position: [0, 0, 1]
