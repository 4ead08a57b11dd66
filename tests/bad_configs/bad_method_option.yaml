# expect: methods.collocation.intervals: option 'intervals' of method 'collocation': expected a value in [1, 5000], got 0
sweeps:
  - {drag: linear, c: [0.01]}
methods:
  collocation: {intervals: 0}
