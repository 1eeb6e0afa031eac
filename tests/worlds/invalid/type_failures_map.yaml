# expect: failures: expected a list
vehicles:
  - position: [0, 0, 1]
failures: {rotor: 1}
