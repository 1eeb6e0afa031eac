# expect: formation.radius: radius 2 m puts the vehicles inside pillar 'off_centre' (needs at least
formation: {vehicles: 4, radius: 2}
room: {size: [8, 8, 4]}
obstacles:
  - {type: pillar, name: off_centre, position: [2, 0, 0], radius: 0.15, height: 3}
