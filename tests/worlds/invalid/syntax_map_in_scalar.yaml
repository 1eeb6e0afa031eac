# expect: invalid YAML
duration: 1: 2
vehicles:
  - position: [0, 0, 1]
