# expect: formation.adaptive: expected true or false
formation: {adaptive: sometimes}
