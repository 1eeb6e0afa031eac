# expect: invalid YAML
name: |x
  hover
vehicles:
  - position: [0, 0, 1]
