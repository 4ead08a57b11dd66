# expect: alias_bomb.yaml: with its aliases expanded, the config nests deeper than 20 levels or holds more than 200000 values
problem: {x0: 0, y0: 3000, x1: 2000, y1: 3000, v0: 200, g: 9.81}
sweeps: [{drag: linear, c: [0.01]}]
methods: {collocation: {}}
figures:
  - &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]
  - &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]
  - &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]
  - &d [*c, *c, *c, *c, *c, *c, *c, *c, *c]
  - &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]
  - &f [*e, *e, *e, *e, *e, *e, *e, *e, *e]
  - &g [*f, *f, *f, *f, *f, *f, *f, *f, *f]
  - &h [*g, *g, *g, *g, *g, *g, *g, *g, *g]
  - &i [*h, *h, *h, *h, *h, *h, *h, *h, *h]
