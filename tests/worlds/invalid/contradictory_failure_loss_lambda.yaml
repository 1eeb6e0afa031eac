# expect: failures.0.loss: loss 0.4 and lambda 0.5 disagree: lambda is what the rotor keeps, loss what it loses (loss = 1 - lambda = 0.5)
vehicles:
  - position: [0, 0, 1]
failures:
  - {rotor: 1, lambda: 0.5, loss: 0.4, time: 1}
