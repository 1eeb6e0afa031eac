# expect: vehicles.0.position: vehicle 'q1' at [3.9, 0, 1], 0.74 m across, does not fit inside the 8 x 8 x 4 m room
vehicles:
  - position: [3.9, 0, 1]
