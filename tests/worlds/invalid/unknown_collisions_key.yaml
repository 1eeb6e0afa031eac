# expect: collisions.enabled: unknown key
vehicles:
  - position: [0, 0, 1]
collisions: {enabled: false}
