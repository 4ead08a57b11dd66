# expect: problem.y1: target height y1 = 6000 m is at or above the energy height e = y0 + v0^2/(2 g) = 5038.74 m; allowed: y1 < e
problem: {x0: 0, y0: 3000, x1: 2000, y1: 6000, v0: 200, g: 9.81}
sweeps:
  - {drag: linear, c: [0.01]}
methods: {collocation: {}}
