# expect: formation.vehicles: expected an integer
formation: {vehicles: 3.5}
