# expect: formation.vehicles: value 100 out of range
formation: {vehicles: 100}
