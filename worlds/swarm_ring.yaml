# A large swarm for cost-per-vehicle measurements: the pillar mission's ring
# (1.38 m between neighbours at 0.6 m/s, 1 m high, prop-wash and FCL
# separations on) without the pillar and the failure, scaled to N vehicles.
# The formation layer flies one ring per world, so N vehicles make a ring of
# radius 1.38 N / (2 pi) at omega = 0.6 / radius in a room 6 m wider than it;
# this file is N = 64. Larger swarms, by --set (worlds/PERFORMANCE.md, "Cost
# per vehicle as the swarm grows"):
#   N = 256:  --set formation.vehicles=256 --set formation.radius=56.23 --set formation.omega=0.010671 --set 'room.size=[119,119,4]'
#   N = 1024: --set formation.vehicles=1024 --set formation.radius=224.9 --set formation.omega=0.0026679 --set 'room.size=[456,456,4]'
name: swarm_ring
duration: 10
room: {size: [35, 35, 4]}
formation:
  type: circle
  vehicles: 64
  radius: 14.06        # m: 1.38 m between neighbours, as circle_pillar.yaml's four
  height: 1.0          # m
  omega: 0.042674      # rad/s: 0.6 m/s on the circle
  adaptive: false
  start: 2.0           # s of hover on the slots before the mission
propwash: {enabled: true}
collisions: {dynamics: false}
vehicles:
  - params: draganflyer
    thrust_to_weight: 5.5
    controller:
      type: baseline
