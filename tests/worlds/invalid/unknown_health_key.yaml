# expect: health.threshold: unknown key 'threshold'
health: {threshold: 0.9}
vehicles:
  - position: [0, 0, 1]
