# expect: vehicles.1.position: vehicle 'q2' starts inside vehicle 'q1'
# Listed by hand, two vehicles 10 cm apart: FCL's EPA cannot measure boxes that deep in each other.
duration: 3
vehicles:
  - name: q1
    position: [0, 0, 1]
  - name: q2
    position: [0.1, 0, 1]
