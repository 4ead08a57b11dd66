# expect: sweeps[0].c[0]: expected a finite number >= 0; got inf
sweeps:
  - {drag: quadratic, c: [.inf]}
methods: {collocation: {}}
