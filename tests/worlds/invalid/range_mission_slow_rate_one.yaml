# expect: mission.slow_rate: must be more than 0 and less than 1
# Slowing at the formation's full speed is not slowing.
formation: {vehicles: 4}
mission: {policy: slow, slow_rate: 1}
