# expect: formation.vehicles: value 1 out of range
formation: {vehicles: 1}
