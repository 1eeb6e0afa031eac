# expect: obstacles.0.radius: pillar 'pillar0' of radius 100000 m at [0, 0] does not fit inside the 8 x 8 m room
# A pillar of radius 1e5 m: FCL's EPA aborted the process on the vehicle inside it.
obstacles:
  - {type: pillar, position: [0, 0, 0], radius: 1e5, height: 3}
vehicles:
  - position: [0, 0, 1]
