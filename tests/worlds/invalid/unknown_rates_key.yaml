# expect: rates.physics: unknown key
rates: {physics: 1000}
vehicles:
  - position: [0, 0, 1]
