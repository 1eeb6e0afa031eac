# expect: formation.communication: range needs its distance
# A range-limited graph without its range would hear nobody or everybody.
formation: {vehicles: 4, communication: range}
