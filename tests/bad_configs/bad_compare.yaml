# expect: compare[0][1]: expected one of collocation; got 'indirect' (str)
sweeps:
  - {drag: linear, c: [0.01]}
methods: {collocation: {}}
compare: [[collocation, indirect]]
