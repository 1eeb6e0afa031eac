# expect: formation.communication.drop: value 1 out of range [0, 0.99]
# Every message lost is no communication at all.
formation: {vehicles: 4, communication: {graph: ring, drop: 1}}
