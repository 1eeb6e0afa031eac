# expect: mission.land_offset: the landing points 5.5 m from the centre are outside the room
# The retiring vehicle lands land_offset outside the circle: at 1.5 + 4 m
# that is beyond the 8 m room's walls.
room: {size: [8, 8, 4]}
formation: {vehicles: 4, radius: 1.5}
mission: {policy: retire, land_offset: 4}
