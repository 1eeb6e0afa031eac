# expect: failures.0.time: the failure at 12 s is after the run's end (duration 10 s): it will never happen
duration: 10
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotor: 1, lambda: 0.5, time: 12}
