# expect: crash.height: unknown key
crash: {height: 1}
vehicles:
  - position: [0, 0, 1]
