# expect: mission.widen_radius: a widened slot 5.5 m from the centre is outside the room
# widen moves the degraded vehicle's slot out by widen_radius: beyond the
# 8 m room's walls it would fly the vehicle into one.
room: {size: [8, 8, 4]}
formation: {vehicles: 4, radius: 1.5}
mission: {policy: widen, widen_radius: 4}
