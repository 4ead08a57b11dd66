# expect: negative_coefficient.yaml:3:29: sweeps[0].c[1]: expected a number >= 0; got -2
sweeps:
  - {drag: constant, c: [1, -2, 5]}
methods: {collocation: {}}
