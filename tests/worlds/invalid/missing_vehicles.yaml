# expect: vehicles: at least one vehicle is needed
duration: 1
