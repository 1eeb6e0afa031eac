# Thesis section 3.3, figs. 3-1 and 3-2: take off, climb to 5 m while
# translating 1 m in x; 80% loss of effectiveness in one rotor (rotor 1, on
# +x) at t = 15 s. Nonlinear dynamics and saturation; no delay, no noise.
# Compare: raven compare worlds/ch3_climb_failure.yaml --inner baseline,mrac,cmrac
name: ch3_climb_failure
duration: 30
room: {size: [10, 10, 8]}
vehicles:
  - name: q1
    params: draganflyer
    # An 80% loss on one rotor: carrying the weight needs T/W >= 4/(2 + 2*0.2)
    # = 1.67, holding yaw as well needs 1/0.2 = 5.0 (vehicles/PHYSICS.md). 5.5
    # leaves 10% margin; at the preset's 2.0 the vehicle must give up yaw and
    # spins (vehicles/INNER_LOOPS.md).
    thrust_to_weight: 5.5
    position: [0, 0, 0.04]       # resting on the floor
    controller:
      type: baseline
      target: [0, 0, 0.04]
      commands:
        - {time: 1.0, position: [1.0, 0.0, 5.0], ramp: 8.0}   # about 0.6 m/s
      r_max: 5.0                 # largest command for (3.23)
      tuning:
        # gamma_Lambda, the health estimate's gain, and gamma_c are not part of (3.23)
        # and not set by the gain rule (vehicles/gain_rule.h): 0 by default (no estimate).
        # The rule's test step is r_max / 10 = 0.5 m here (r_max above).
        cmrac: {gamma_Lambda: 0.01, gamma_c: 1.0}
failures:
  - {vehicle: q1, rotor: 1, lambda: 0.2, time: 15}
