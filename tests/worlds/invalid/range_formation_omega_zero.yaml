# expect: formation.omega: must not be 0
formation: {omega: 0}
