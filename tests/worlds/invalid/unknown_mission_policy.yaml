# expect: mission.policy: unknown policy 'land' (known: none, widen, retire, slow)
# The mission manager's policies (formation/mission.h).
formation: {vehicles: 4}
mission: {policy: land}
