# Thesis section 5.3.2, fig. 5-8 and tables 5.1-5.3: aggressive altitude
# steps between 0.6 and 1.6 m every 5 s; a 25% loss of collective thrust at
# t = 26 s, during an upward step; 40 ms loop delay, motion capture, noise.
# Error windows as in table 5.1: before (< 26 s), transient (26-36 s), after.
name: ch5_altitude_steps
duration: 60
delay: 0.04
noise: {position: 0.001, attitude: 0.002}
vehicles:
  - name: q1
    params: draganflyer_flight
    thrust_to_weight: 1.45
    position: [0, 0, 1.1]
    controller:
      type: baseline
      target: [0, 0, 1.1]
      calibration: 2.0
      r_max: 1.6
      commands:
        - {time: 5, position: [0, 0, 0.6]}
        - {time: 10, position: [0, 0, 1.6]}
        - {time: 15, position: [0, 0, 0.6]}
        - {time: 20, position: [0, 0, 1.6]}
        - {time: 25, position: [0, 0, 0.6]}
        - {time: 30, position: [0, 0, 1.6]}
        - {time: 35, position: [0, 0, 0.6]}
        - {time: 40, position: [0, 0, 1.6]}
        - {time: 45, position: [0, 0, 0.6]}
        - {time: 50, position: [0, 0, 1.6]}
        - {time: 55, position: [0, 0, 0.6]}
      tuning:
        # gamma_Lambda, the health estimate's gain, is not part of (3.23) and is
        # not set by the gain rule (vehicles/gain_rule.h): 0 by default (no estimate).
        cmrac: {gamma_Lambda: 0.01}
failures:
  - {vehicle: q1, rotor: all, lambda: 0.75, time: 26}
