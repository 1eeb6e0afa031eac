# expect: formation.vehicles: the formation has 4 slots but the scenario lists 3 vehicles
formation: {vehicles: 4, radius: 1.5, height: 1.0}
obstacles:
  - {type: pillar, name: pillar, position: [0, 0, 0], radius: 0.15, height: 3}
vehicles:
  - {name: a}
  - {name: b}
  - {name: c}
