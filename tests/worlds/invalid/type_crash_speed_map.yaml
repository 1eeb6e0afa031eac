# expect: crash.speed: expected a number
vehicles:
  - position: [0, 0, 1]
crash: {speed: {max: 2}}
