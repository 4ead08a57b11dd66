# expect: sweeps[0].c: empty sweep: expected at least one coefficient
sweeps:
  - {drag: linear, c: []}
methods: {collocation: {}}
