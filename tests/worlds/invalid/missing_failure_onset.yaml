# expect: failures.0: a failure needs its onset: time: T (s), or phase: theta_fail (rad) in a formation
# Without either it used to take effect at t = 0, before anything flies.
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotor: 1, lambda: 0.5}
