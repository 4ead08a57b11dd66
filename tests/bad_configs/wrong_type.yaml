# expect: wrong_type.yaml:4:57: sweeps[1].c.count: expected an integer from 1 to 100000; got 'three' (str)
sweeps:
  - {drag: constant, c: [1, 2]}
  - {drag: linear, c: {linspace: [0.005, 0.025], count: three}}
methods: {collocation: {}}
