# Thesis section 3.6, fig. 3-6: as ch3_hover_failure, with a 50% loss. The
# baseline went past 3 m toward the wall; the adaptive loop recovered.
# 50% on one rotor needs T/W 1.33: the flight vehicle is at its limit.
name: ch3_hover_failure_50
duration: 20
delay: 0.04
noise: {position: 0.001, attitude: 0.002}
vehicles:
  - name: q1
    params: draganflyer
    # Holding yaw with one rotor at 0.5 of its thrust needs T/W >= 1/0.5 = 2.00
    # (vehicles/PHYSICS.md); 2.5 leaves margin. The flight vehicle's 1.33 cannot.
    thrust_to_weight: 2.5
    position: [0, 0, 1.0]
    controller:
      type: baseline
      target: [0, 0, 1.0]
      calibration: 2.0           # section 3.5 hover calibration
failures:
  - {vehicle: q1, rotor: 1, lambda: 0.50, time: 4}
