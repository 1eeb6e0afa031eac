# The default world (the main job) is the flight-test mission of section 6.4.
# Thesis section 6.4, tables 6.3-6.4, figs. 6-7 to 6-10: the flight test.
# Three quadrotors circle the pillar; at theta_fail = -0.79 rad vehicle q1
# loses 50% of the thrust of its leftmost rotor (rotor 3, on -x); 40 ms loop
# delay, 100 Hz motion capture, noise; prop-wash on. Compare:
#   raven compare worlds/circle_pillar_flight.yaml --inner baseline,mrac --outer baseline,adaptive
name: default
duration: 30
delay: 0.04
noise: {position: 0.001, attitude: 0.002}
room: {size: [8, 8, 4]}
obstacles:
  - {type: pillar, name: pillar, position: [0, 0, 0], radius: 0.15, height: 3.0}
formation:
  type: circle
  vehicles: 3
  radius: 1.5          # m: 0.98 m of clearance from the pillar, 1.86 m between neighbours
  height: 1.0          # m
  omega: 0.4           # rad/s: 0.6 m/s on the circle, a 16 s lap
  adaptive: false      # the outer loop; raven compare --outer flips it
  alpha: 50            # 1/rad^2, slope of g at 0.5 (6.15)
  beta: 0.04           # rad^2: g = 0.5 when sum e_track^2 = 0.04 (0.2 rad on one vehicle)
  start: 2.0           # s of hover on the slots before the mission
propwash: {enabled: true}
collisions: {dynamics: false}   # as the thesis's sims: vehicles pass through, events are counted
vehicles:
  - params: draganflyer
    # 50% on one rotor: holding yaw needs T/W >= 1/0.5 = 2.0 (vehicles/PHYSICS.md); 2.5 leaves margin.
    thrust_to_weight: 2.5
    controller:
      type: baseline
      tuning:
        # gamma_Lambda, the health estimate's gain, is not part of (3.23) and is
        # not set by the gain rule (vehicles/gain_rule.h): 0 by default (no estimate).
        cmrac: {gamma_Lambda: 0.01}
failures:
  - {vehicle: q1, rotor: 3, lambda: 0.5, phase: -0.79}
