# expect: formation.theta_max: value 4 out of range
formation: {theta_max: 4}
