# expect: vehicles.1.name: duplicate vehicle name 'a'
vehicles:
  - {name: a, position: [0, 0, 1]}
  - {name: a, position: [1, 0, 1]}
