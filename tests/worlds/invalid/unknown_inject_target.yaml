# expect: inject.0.into: unknown target 'motor'
vehicles:
  - position: [0, 0, 1]
inject:
  - {vehicle: q1, into: motor}
