# expect: vehicles.0.mass: each rotor could make
# Before, this validated and the watchdog stopped the run at step 1 (rotor thrust past 1e4 N).
duration: 3
vehicles:
  - position: [0, 0, 1]
    mass: 1e6
