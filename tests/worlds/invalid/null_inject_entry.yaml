# expect: inject.0: expected a mapping
vehicles:
  - position: [0, 0, 1]
inject:
  -
