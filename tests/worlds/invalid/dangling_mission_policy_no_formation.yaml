# expect: mission.policy: a mission policy acts on a formation; this scenario has none
# A policy re-spaces, slows or retires formation vehicles: without a
# formation there is nothing for it to act on.
vehicles:
  - position: [0, 0, 1]
mission: {policy: slow}
