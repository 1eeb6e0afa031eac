# expect: formation.communication: unknown communication graph 'star' (known: all, ring, range)
# What each vehicle's outer loop hears (formation/communication.h).
formation: {vehicles: 4, communication: star}
