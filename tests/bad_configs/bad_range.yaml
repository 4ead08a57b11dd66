# expect: sweeps[0].c.logspace[0]: expected a number > 0; got 0
sweeps:
  - {drag: quadratic, c: {logspace: [0, 1.0e-4], count: 5}}
methods: {collocation: {}}
