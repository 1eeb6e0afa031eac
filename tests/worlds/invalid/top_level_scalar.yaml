# expect: top level
just some words
