# expect: invalid YAML
duration: *nope
vehicles:
  - position: [0, 0, 1]
