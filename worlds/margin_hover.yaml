# Delay margins on the quadrotor (raven margin, thesis 4.2.4 on the ch. 3
# vehicle): the ch3_hover_failure vehicle and loops, no failure, starting
# 0.3 m off its hover point, with the flight tests' 40 ms loop delay. `raven
# margin worlds/margin_hover.yaml --controller mrac` raises the true delay
# (key delay) with the inner loops designed for 40 ms (key design_delay).
name: margin_hover
duration: 20
delay: 0.04
design_delay: 0.04
noise: {position: 0.001, attitude: 0.002}
vehicles:
  - name: q1
    params: draganflyer
    position: [0.3, 0, 1.0]
    controller:
      type: baseline
      target: [0, 0, 1.0]
      calibration: 2.0
