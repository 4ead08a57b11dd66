# expect: unknown_key.yaml:2:1: sweep: unknown key (did you mean 'sweeps'?); allowed: title, problem, sweeps
sweep:
  - {drag: linear, c: [0.01]}
sweeps:
  - {drag: linear, c: [0.01]}
methods: {collocation: {}}
