# expect: inject.0.what: unknown key
vehicles:
  - position: [0, 0, 1]
inject:
  - {vehicle: q1, what: nan}
