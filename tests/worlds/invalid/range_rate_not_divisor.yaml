# expect: rates.sensor: rate 300 Hz is not a whole divisor
rates: {sensor: 300}
vehicles:
  - position: [0, 0, 1]
