# expect: failures.0.phase: value 4 out of range
formation: {vehicles: 4, radius: 1.5, height: 1.0}
obstacles:
  - {type: pillar, name: pillar, position: [0, 0, 0], radius: 0.15, height: 3}
failures:
  - {vehicle: 0, rotor: 1, lambda: 0.5, phase: 4}
