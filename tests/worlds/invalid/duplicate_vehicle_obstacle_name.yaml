# expect: vehicles.0.name: vehicle name 'pillar' is already an obstacle's name
obstacles:
  - {name: pillar, position: [2, 2, 0]}
vehicles:
  - {name: pillar}
