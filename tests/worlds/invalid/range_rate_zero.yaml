# expect: rates.controller: must be > 0
rates: {controller: 0}
vehicles:
  - position: [0, 0, 1]
