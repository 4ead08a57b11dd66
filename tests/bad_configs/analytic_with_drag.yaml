# expect: methods.analytic: method 'analytic' solves only drag 'none'; the sweeps also have linear
sweeps:
  - {drag: linear, c: [0.01]}
methods: {analytic: {}}
