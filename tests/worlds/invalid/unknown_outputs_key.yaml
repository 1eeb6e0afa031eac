# expect: outputs.video: unknown key
vehicles:
  - position: [0, 0, 1]
outputs: {video: true}
