# expect: vehicles: at least one vehicle is needed
name: "hover
vehicles:
  - position: [0, 0, 1]
