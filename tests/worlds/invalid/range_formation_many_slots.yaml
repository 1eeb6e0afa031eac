# expect: formation.vehicles: value 2000 out of range
formation: {vehicles: 2000}
