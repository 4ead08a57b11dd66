# expect: figures[1]: figure 'multiplier' needs methods 'indirect' and one of collocation, multiple_shooting
sweeps:
  - {drag: linear, c: [0.01]}
methods: {collocation: {}}
figures: [paths, multiplier]
