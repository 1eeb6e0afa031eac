# expect: inject.0.time: value -2 out of range
vehicles:
  - position: [0, 0, 1]
inject:
  - {vehicle: 0, time: -2, into: abort}
