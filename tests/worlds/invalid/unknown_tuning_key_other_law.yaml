# expect: vehicles.0.controller.tuning.cmrac.bogus: unknown key
# The law flown is mrac; the cmrac section is checked too (compare --inner cmrac flies it).
vehicles:
  - controller: {type: mrac, tuning: {cmrac: {bogus: 1}}}
