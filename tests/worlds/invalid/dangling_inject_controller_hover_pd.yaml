# expect: inject.0.into: vehicle 'q1' flies hover_pd
vehicles:
  - position: [0, 0, 1]
inject:
  - {vehicle: q1, into: controller}
