# expect: health.track_error_healthy: needs track_error_above
# The healthy threshold of the tracking error is the hysteresis of the
# degraded one; alone it decides nothing.
vehicles:
  - position: [0, 0, 1]
health: {track_error_healthy: 0.1}
