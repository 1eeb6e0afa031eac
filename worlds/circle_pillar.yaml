# Thesis section 6.3, tables 6.1-6.2, figs. 6-4 to 6-6: four quadrotors
# circle a pillar counter-clockwise in formation; at theta_fail = -2.06 rad
# vehicle q1 loses 75% of the thrust of its leftmost rotor (rotor 3, on -x:
# the heading is held at 0, so -x is always the left as seen from +y... the
# "leftmost" of fig. 6-4). Compare the four inner/outer combinations:
#   raven compare worlds/circle_pillar.yaml --inner baseline,mrac --outer baseline,adaptive
name: circle_pillar
duration: 30
room: {size: [8, 8, 4]}
obstacles:
  - {type: pillar, name: pillar, position: [0, 0, 0], radius: 0.15, height: 3.0}
formation:
  type: circle
  vehicles: 4
  radius: 1.5          # m: 0.98 m of clearance from the pillar, 1.38 m between neighbours
  height: 1.0          # m
  omega: 0.4           # rad/s: 0.6 m/s on the circle, a 16 s lap
  adaptive: false      # the outer loop; raven compare --outer flips it
  alpha: 50            # 1/rad^2, slope of g at 0.5 (6.15)
  beta: 0.04           # rad^2: g = 0.5 when sum e_track^2 = 0.04 (0.2 rad on one vehicle)
  start: 2.0           # s of hover on the slots before the mission
  ramp: 0             # the slots start at omega r at once, as (6.9) is written: the thesis's
                      # simulation, whose vehicle (T/W 5.5, no delay) carries the step
propwash: {enabled: true}
collisions: {dynamics: false}   # as the thesis's sims: vehicles pass through, events are counted
vehicles:
  - params: draganflyer
    # 75% on one rotor: holding yaw needs T/W >= 1/0.25 = 4.0; 80% (the
    # thesis's other sweep, fig. 6-6) needs 5.0. 5.5 covers both with margin
    # (worlds/SWEEP.md); at 75% the failed rotor does not saturate, so 4.5
    # and 5.5 fly the same.
    thrust_to_weight: 5.5
    controller:
      type: baseline
      tuning:
        # gamma_Lambda, the health estimate's gain, is not part of (3.23) and is
        # not set by the gain rule (vehicles/gain_rule.h): 0 by default (no estimate).
        cmrac: {gamma_Lambda: 0.01}
failures:
  - {vehicle: q1, rotor: 3, lambda: 0.25, phase: -2.06}
