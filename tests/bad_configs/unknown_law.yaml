# expect: sweeps[0].drag: expected one of constant, linear, none, quadratic; got 'cubic' (str)
sweeps:
  - {drag: cubic, c: [1]}
methods: {collocation: {}}
