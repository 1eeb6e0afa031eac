# expect: vehicles.0.masss: unknown key
vehicles:
  - position: [0, 0, 1]
    masss: 2
