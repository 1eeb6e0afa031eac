# expect: formation.communication.forget: must be > 0
# A sender forgotten at once would never be heard.
formation: {vehicles: 4, communication: {graph: ring, forget: 0}}
