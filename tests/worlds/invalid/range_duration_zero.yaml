# expect: duration: must be more than 0 s
# A mission of no steps flies nothing; it used to validate and print empty figures.
duration: 0
vehicles:
  - position: [0, 0, 1]
