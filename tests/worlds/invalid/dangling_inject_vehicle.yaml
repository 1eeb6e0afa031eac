# expect: inject.0.vehicle: no vehicle 'q7'
vehicles:
  - position: [0, 0, 1]
inject:
  - {vehicle: q7}
