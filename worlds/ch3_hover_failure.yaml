# Thesis section 3.6, figs. 3-5 to 3-7: hover, then a 45% loss of thrust in
# the rotor on +x at t = 4 s, with the flight tests' 40 ms loop delay,
# 100 Hz motion capture and noise. ch3_hover_failure_50.yaml is the 50% case.
name: ch3_hover_failure
duration: 20
delay: 0.04
noise: {position: 0.001, attitude: 0.002}
vehicles:
  - name: q1
    params: draganflyer
    # Holding yaw with one rotor at 0.55 of its thrust needs T/W >= 1/0.55 = 1.82
    # (vehicles/PHYSICS.md); 2.5 leaves margin. The flight vehicle's 1.33 cannot.
    thrust_to_weight: 2.5
    position: [0, 0, 1.0]
    controller:
      type: baseline
      target: [0, 0, 1.0]
      calibration: 2.0           # section 3.5 hover calibration
      tuning:
        # Fractions of the (3.23) gains: of the values of the grid 1, 0.3, 0.1, ... that fly
        # this world with both neighbours flying it too, the one with the lowest error norm
        # (worlds/tools/gain_fraction.py; the table is in vehicles/INNER_LOOPS.md).
        mrac: {gain_scale: 0.03}
        cmrac: {gain_scale: 0.01, gamma_Lambda: 0.0, gamma_c: 1.0}   # gamma_Lambda 0.01 crashes here
        apc: {gain_scale: 0.03}
        bgf: {gain_scale: 0.03}
        capc: {gain_scale: 0.01}
        tdr: {gain_scale: 0.01}
failures:
  - {vehicle: q1, rotor: 1, lambda: 0.55, time: 4}
