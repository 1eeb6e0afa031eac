# Hover: one Draganflyer-class vehicle holding 1 m above the floor with the
# skeleton's PD hover loop. The smallest end-to-end world.
name: hover
duration: 10        # s
dt: 0.001           # s, physics step
seed: 1
room:
  size: [8, 8, 4]   # m
  walls: true
rates:
  sensor: 100       # Hz, motion capture
  controller: 100   # Hz
  log: 100          # Hz
vehicles:
  - name: q1
    params: draganflyer
    position: [0, 0, 1.0]
    controller:
      type: hover_pd
      target: [0, 0, 1.0]
