# expect: top level
42
