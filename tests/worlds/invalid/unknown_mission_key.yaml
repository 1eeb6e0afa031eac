# expect: mission.policies: unknown key 'policies'
formation: {vehicles: 4}
mission: {policies: widen}
