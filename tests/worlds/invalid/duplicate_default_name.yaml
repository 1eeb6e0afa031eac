# expect: vehicles.1.name: duplicate vehicle name 'q1'
vehicles:
  - {position: [0, 0, 1]}
  - {name: q1, position: [1, 0, 1]}
