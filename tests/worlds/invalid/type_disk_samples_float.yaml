# expect: propwash.disk_samples: expected an integer
vehicles:
  - position: [0, 0, 1]
propwash: {disk_samples: 2.5}
