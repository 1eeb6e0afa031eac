# expect: failures.0.rotors: unknown key
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotors: 1, lambda: 0.5}
