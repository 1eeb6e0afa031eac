# expect: formation.speed: unknown key
formation: {speed: 1}
