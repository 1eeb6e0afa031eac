# expect: formation.communication.range: a range only applies to graph: range
formation: {vehicles: 4, communication: {graph: ring, range: 2}}
