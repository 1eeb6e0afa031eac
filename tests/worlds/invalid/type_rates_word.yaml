# expect: rates.log: expected a number
vehicles:
  - position: [0, 0, 1]
rates: {log: fast}
