# expect: formation.radius: radius 0.3 m puts the vehicles inside pillar
formation: {vehicles: 4, radius: 0.3}
obstacles:
  - {type: pillar, name: pillar, position: [0, 0, 0], radius: 0.15, height: 3}
