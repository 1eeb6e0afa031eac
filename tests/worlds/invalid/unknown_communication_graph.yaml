# expect: formation.communication: unknown communication graph 'star' (known: all, ring, range)
# What each vehicle's outer loop hears (issue 20, formation/communication.h).
formation: {vehicles: 4, communication: star}
