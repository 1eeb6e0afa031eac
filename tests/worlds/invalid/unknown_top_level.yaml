# expect: vehicels: unknown key 'vehicels'
duration: 1
vehicels: []
