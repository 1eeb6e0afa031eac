# expect: vehicles: at least one vehicle
# nothing but a comment
