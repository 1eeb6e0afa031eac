# expect: formation.type: unknown formation 'line'
formation: {type: line}
