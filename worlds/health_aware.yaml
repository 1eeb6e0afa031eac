# Beyond the thesis (section 7.2): a health-aware swarm. The
# pillar mission of chapter 6 (worlds/circle_pillar.yaml: four quadrotors,
# q1 loses 75% of rotor 3 at theta_fail = -2.06 rad), with a mission
# manager that reads each vehicle's health and acts on it:
#   health:   degraded when the inner loop's estimate lambda_hat falls below
#             0.95 or the vehicle is more than 0.3 m off its command, either
#             for 0.5 s (formation/health.h; why these thresholds:
#             formation/README.md, "Health monitor"). The tracking error is
#             what lets a baseline inner loop, which estimates nothing, be
#             found degraded.
#   mission:  the policy (formation/mission.h): none, widen, retire, slow.
#             retire (here) flies the degraded vehicle out of the circle in
#             its gap and lands it 1.5 m outside; the others re-space to 3.
# Compare the four loop pairs, or the policies:
#   raven compare worlds/health_aware.yaml --inner baseline,mrac --outer baseline,adaptive
#   raven sweep worlds/health_aware.yaml --theta-fail -3.14159:3.14159:36 --loss 0.75,0.8 \
#     --combos all --set mission.policy=none,widen,retire,slow --jobs 2
name: health_aware
duration: 30
room: {size: [8, 8, 4]}
obstacles:
  - {type: pillar, name: pillar, position: [0, 0, 0], radius: 0.15, height: 3.0}
formation:
  type: circle
  vehicles: 4
  radius: 1.5
  height: 1.0
  omega: 0.4
  adaptive: false
  alpha: 50
  beta: 0.04
  start: 2.0
  ramp: 0             # the slots start at omega r at once, as (6.9) is written: the thesis's
                      # simulation, whose vehicle (T/W 5.5, no delay) carries the step
  communication: {graph: all}   # or ring, or {range: R, delay: s, drop: p} (formation/communication.h)
health:
  degraded_below: 0.95
  healthy_above: 0.97
  dwell: 0.5
  clear_dwell: 2.0
  # No-failure missions of the three formation worlds, 3 laws x 2 outer
  # loops x 5 seeds, stay within 0.213 m of their commands (formation/README.md).
  track_error_above: 0.3
  track_error_healthy: 0.15
mission:
  policy: retire
  land_offset: 1.5     # m outside the circle: 1.5 m clear of every slot on it
  land_speed: 0.3      # m/s: out, then down
  respace: 4.0         # s for the others to reach their new slots
propwash: {enabled: true}
collisions: {dynamics: false}
vehicles:
  - params: draganflyer
    thrust_to_weight: 5.5   # as circle_pillar.yaml (worlds/SWEEP.md)
    controller:
      type: baseline
      # The gain rule's defaults (vehicles/INNER_LOOPS.md, "The gain rule"), the
      # same loops as circle_pillar.yaml's, so that the policies compare with
      # the mission without a manager.
      tuning:
        # gamma_Lambda, the health estimate's gain, is not part of (3.23) and is
        # not set by the gain rule (vehicles/gain_rule.h): 0 by default (no estimate).
        cmrac: {gamma_Lambda: 0.01}
failures:
  - {vehicle: q1, rotor: 3, lambda: 0.25, phase: -2.06}
