# expect: formation.vehicles: 64 vehicles on a 1.5 m circle start inside one another
# 64 slots 0.15 m apart: FCL's EPA failed on the overlapping vehicles.
formation: {vehicles: 64, radius: 1.5}
vehicles:
  - {params: draganflyer}
