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
failures:
  - {vehicle: q1, rotor: 1, lambda: 0.55, time: 4}
