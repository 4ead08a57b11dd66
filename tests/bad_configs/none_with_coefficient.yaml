# expect: sweeps[0].c: drag 'none' has no coefficient; omit c or give 0
problem: {x0: 0, y0: 3000, x1: 2000, y1: 3000, v0: 200, g: 9.81}
sweeps: [{drag: none, c: 5}]
methods: {analytic: {}}
