# expect: propwash.strength: unknown key
vehicles:
  - position: [0, 0, 1]
propwash: {strength: 2}
