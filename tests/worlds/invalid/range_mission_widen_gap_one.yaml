# expect: mission.widen_gap: must be more than 1
# A widened gap of 1 healthy gap is no widening.
formation: {vehicles: 4}
mission: {policy: widen, widen_gap: 1}
