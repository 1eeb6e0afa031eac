# expect: a key must be a plain name
? [a, b]
: 1
vehicles:
  - position: [0, 0, 1]
