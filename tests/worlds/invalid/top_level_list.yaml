# expect: top level
- duration: 1
- vehicles: []
