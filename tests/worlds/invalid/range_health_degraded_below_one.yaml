# expect: health.degraded_below: must be more than 0 and less than 1
# An effectiveness estimate of 1 is a healthy vehicle: a threshold of 1
# would decide every vehicle degraded.
vehicles:
  - position: [0, 0, 1]
health: {degraded_below: 1}
