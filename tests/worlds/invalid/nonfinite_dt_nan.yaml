# expect: dt: expected a finite number, got '.nan'
dt: .nan
vehicles:
  - position: [0, 0, 1]
