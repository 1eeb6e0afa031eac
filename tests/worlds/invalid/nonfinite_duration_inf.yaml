# expect: duration: expected a finite number, got '.inf'
duration: .inf
vehicles:
  - position: [0, 0, 1]
