# expect: health.healthy_above: must be above degraded_below (0.95)
# The health monitor's band is its hysteresis: clearing below the degrading
# threshold would decide healthy and degraded at once.
vehicles:
  - position: [0, 0, 1]
health: {degraded_below: 0.95, healthy_above: 0.9}
