# expect: vehicles: at least one vehicle is needed
vehicles: []
