# expect: delay: 2 s is 200 controller steps; vehicles.0.controller (apc) is designed on at most 100
delay: 2
vehicles:
  - position: [0, 0, 1]
    controller: {type: apc}
