# expect: methods.spline.nn: option 'nn': unknown for method 'spline'; allowed:
sweeps:
  - {drag: linear, c: [0.01]}
methods:
  spline: {nn: 20}
