# expect: formation.height: above the room's height
formation: {height: 9}
