# expect: vehicles: expected a list
vehicles: {name: q1}
