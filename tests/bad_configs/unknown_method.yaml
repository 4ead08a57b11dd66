# expect: methods.colocation: unknown method (did you mean 'collocation'?); allowed: analytic, collocation, indirect, multiple_shooting, spline
sweeps:
  - {drag: linear, c: [0.01]}
methods:
  colocation: {intervals: 20}
