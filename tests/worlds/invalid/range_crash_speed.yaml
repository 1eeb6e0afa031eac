# expect: crash.speed: must be > 0
crash: {speed: 0}
vehicles:
  - position: [0, 0, 1]
