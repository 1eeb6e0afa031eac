# Thesis section 5.3.1, fig. 5-6: hold 1.1 m; a 25% loss of collective
# thrust at t = 4 s; 40 ms loop delay, 100 Hz motion capture, noise.
name: ch5_altitude_regulation
duration: 16
delay: 0.04
noise: {position: 0.001, attitude: 0.002}
vehicles:
  - name: q1
    params: draganflyer_flight
    thrust_to_weight: 1.45       # 1.33 would leave exactly zero margin after a 25% loss (see docs)
    position: [0, 0, 1.1]
    controller:
      type: baseline
      target: [0, 0, 1.1]
      calibration: 2.0
      tuning:
        # gamma_Lambda, the health estimate's gain, is not part of (3.23) and is
        # not set by the gain rule (vehicles/gain_rule.h): 0 by default (no estimate).
        cmrac: {gamma_Lambda: 0.01}
failures:
  - {vehicle: q1, rotor: all, lambda: 0.75, time: 4}
