# expect: invalid YAML
vehicles:
  - position: [0 0, 1]
    mass: {a b: }
}
