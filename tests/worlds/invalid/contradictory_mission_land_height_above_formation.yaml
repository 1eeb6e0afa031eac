# expect: mission.land_height: must be below the formation's height (1 m)
# The retired vehicle goes down to its landing height: one above the
# formation would be a jump up, not a landing.
formation: {vehicles: 4, height: 1.0}
mission: {policy: retire, land_height: 2}
