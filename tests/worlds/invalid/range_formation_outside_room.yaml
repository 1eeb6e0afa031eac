# expect: formation.radius: vehicle 'q1' at [3.8, 0, 1], 0.74 m across, does not fit inside the 8 x 8 x 4 m room centred on the origin (room.size): its slot is 3.8 m from the centre
formation: {vehicles: 3, radius: 3.8, height: 1}
vehicles:
  - {params: draganflyer}
