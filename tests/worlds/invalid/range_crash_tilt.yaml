# expect: crash.tilt: value 0 out of range
crash: {tilt: 0}
vehicles:
  - position: [0, 0, 1]
