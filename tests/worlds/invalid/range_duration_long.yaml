# expect: duration: value 100000 out of range
# At most 3600 s (an hour of flight): the time series of a longer mission would be gigabytes.
duration: 1e5
vehicles:
  - position: [0, 0, 1]
