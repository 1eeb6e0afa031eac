# expect: formation.bias: unknown bias source
formation: {bias: guesses}
