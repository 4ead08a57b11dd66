# The frictionless check: the closed-form cycloid (paper section 2) against the direct methods.
title: "Frictionless brachistochrone: the cycloid against the direct methods"
problem: {x0: 0, y0: 3000, x1: 2000, y1: 3000, v0: 200, g: 9.81}
sweeps:
  - {drag: none}
methods:
  analytic: {}
  collocation: {}
  multiple_shooting: {}
compare:
  - [analytic, collocation]
  - [analytic, multiple_shooting]
figures: [paths]
output: results/frictionless
