# The paper's study (Craifaleanu & Petre, INCAS Bulletin 7(2), 2015, section 5, Figs 2-4):
# three drag laws, each with three coefficients chosen so that the initial drag deceleration
# r(v0) at v0 = 200 m/s is 1, 2 and 5 m/s^2; solved by direct collocation, by the indirect
# shooting of system (24) and by the paper's spline method, and compared.
title: "Brachistochrone with drag: the paper's three drag laws"
problem: {x0: 0, y0: 3000, x1: 2000, y1: 3000, v0: 200, g: 9.81}
sweeps:
  - {drag: constant, c: [1, 2, 5]}             # r = c          (32), m/s^2
  - {drag: linear, c: [0.005, 0.01, 0.025]}    # r = c v        (33), 1/s
  - {drag: quadratic, c: [2.5e-5, 5e-5, 1.25e-4]}  # r = c v^2  (34), 1/m
methods:
  collocation: {intervals: 20, degree: 3}
  indirect: {}
  spline: {}
compare:
  - [collocation, indirect]
  - [collocation, spline]
figures: [paths, direct_vs_indirect, trends, multiplier]
output: results/paper
