# expect: vehicles: expected a list
vehicles: q1
