# expect: sweeps[0].c[0]: expected a magnitude at most 1e+12; got 10000000000000.0
problem: {x0: 0, y0: 3000, x1: 2000, y1: 3000, v0: 200, g: 9.81}
sweeps: [{drag: linear, c: [1.0e13]}]
methods: {collocation: {}}
