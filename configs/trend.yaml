# Dense sweeps for the trends of the minimum time, the trough depth and the final speed
# against the drag coefficient (collocation only, warm-started along each law's sweep).
# The upper ends give an initial drag deceleration r(v0) of 8 m/s^2; constant drag becomes
# infeasible at c = 10 m/s^2 for these data (the energy bound of docs/model.md).
title: "Trends against the drag coefficient"
problem: {x0: 0, y0: 3000, x1: 2000, y1: 3000, v0: 200, g: 9.81}
sweeps:
  - {drag: constant, c: {linspace: [0, 8], count: 201}}
  - {drag: linear, c: {linspace: [0, 0.04], count: 201}}
  - {drag: quadratic, c: {linspace: [0, 2.0e-4], count: 201}}
methods:
  collocation: {}
figures: [trends]
output: results/trend
