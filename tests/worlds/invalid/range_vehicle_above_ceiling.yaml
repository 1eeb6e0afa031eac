# expect: vehicles.0.position: vehicle 'q1' at [0, 0, 4.5] starts above the room's ceiling (4 m, room.size)
vehicles:
  - position: [0, 0, 4.5]
