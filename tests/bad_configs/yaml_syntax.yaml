# expect: yaml_syntax.yaml:7:8: YAML syntax error: 
problem: {x0: 0, y0: 3000, x1: 2000, y1: 3000, v0: 200}
sweeps:
  - {drag: linear, c: [0.01]}
methods:
  collocation: {intervals: 20
figures: [paths]
