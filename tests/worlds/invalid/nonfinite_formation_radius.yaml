# expect: formation.radius: expected a finite number
formation: {radius: .inf}
