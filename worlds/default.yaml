# The default world, until the pillar mission of issue 5 replaces it: one
# Draganflyer-class vehicle hovering at 1 m on the skeleton's PD loop loses
# 25% of its collective thrust at t = 5 s (the chapter 5 failure). The PD
# loop has no integral action, so it settles lower: the sag the adaptive
# inner loops of issue 4 are there to remove.
name: default
duration: 12        # s
dt: 0.001           # s, physics step
seed: 1
delay: 0.04         # s, controller output to motors (flight tests)
room:
  size: [8, 8, 4]   # m
  walls: true
rates:
  sensor: 100       # Hz, motion capture
  controller: 100   # Hz
  log: 100          # Hz
noise:
  position: 0.001   # m, 1 sigma
  attitude: 0.002   # rad, 1 sigma
vehicles:
  - name: q1
    params: draganflyer
    position: [0, 0, 1.0]
    controller:
      type: hover_pd
      target: [0, 0, 1.0]
failures:
  - vehicle: q1
    rotor: all
    lambda: 0.75
    time: 5.0
