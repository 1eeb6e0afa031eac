# expect: propwash.disk_samples: value 0 out of range
vehicles:
  - position: [0, 0, 1]
propwash: {disk_samples: 0}
