# The classic brachistochrone: from rest at (0, 10) m to (10, 5) m, g = 9.80665 m/s^2, no drag.
# Exact minimum time 1.8016031 s (the cycloid). The start has a vertical tangent, which the
# graph form y(x) cannot represent: collocation runs in the time form.
title: "Classic brachistochrone benchmark"
problem: {x0: 0, y0: 10, x1: 10, y1: 5, v0: 0, g: 9.80665}
sweeps:
  - {drag: none}
methods:
  analytic: {}
  collocation: {form: time}
compare:
  - [analytic, collocation]
figures: [paths]
output: results/benchmark
