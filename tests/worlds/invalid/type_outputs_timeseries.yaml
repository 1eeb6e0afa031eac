# expect: outputs.timeseries: expected true or false
vehicles:
  - position: [0, 0, 1]
outputs: {timeseries: 3}
