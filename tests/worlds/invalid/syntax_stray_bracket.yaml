# expect: invalid YAML
duration: 1
]
vehicles:
  - position: [0, 0, 1]
