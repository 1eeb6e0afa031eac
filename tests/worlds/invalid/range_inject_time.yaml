# expect: inject.0.time: value -1 out of range
vehicles:
  - position: [0, 0, 1]
inject:
  - {vehicle: 0, time: -1}
