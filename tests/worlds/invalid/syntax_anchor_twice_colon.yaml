# expect: invalid YAML
duration: &a 1
seed: *b
vehicles:
  - position: [0, 0, 1]
