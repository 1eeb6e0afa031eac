# Benchmark world for render/bench/render_bench.sh: 60 s, four vehicles
# around the pillar, one rotor failure at 20 s. Not a test.
name: render_bench
duration: 60
dt: 0.001
room: {size: [8, 8, 4], walls: true}
obstacles: [{type: pillar, name: pillar, position: [0, 0, 0], radius: 0.15, height: 3}]
vehicles:
  - {name: q1, position: [1.5, 0, 1.0], controller: {type: hover_pd, target: [1.2, 0.6, 1.2]}}
  - {name: q2, position: [0, 1.5, 1.0], controller: {type: hover_pd, target: [-0.6, 1.2, 1.2]}}
  - {name: q3, position: [-1.5, 0, 1.0], controller: {type: hover_pd, target: [-1.2, -0.6, 1.2]}}
  - {name: q4, position: [0, -1.5, 1.0], controller: {type: hover_pd, target: [0.6, -1.2, 1.2]}}
failures: [{vehicle: q1, rotor: 1, lambda: 0.8, time: 20}]
