# expect: problem.x1: expected a value greater than x0 = 0.0, got -5.0
problem: {x0: 0, y0: 3000, x1: -5, y1: 3000, v0: 200, g: 9.81}
sweeps:
  - {drag: linear, c: [0.01]}
methods: {collocation: {}}
