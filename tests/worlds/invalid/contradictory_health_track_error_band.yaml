# expect: health.track_error_healthy: must be at most track_error_above (0.3 m)
vehicles:
  - position: [0, 0, 1]
health: {track_error_above: 0.3, track_error_healthy: 0.5}
