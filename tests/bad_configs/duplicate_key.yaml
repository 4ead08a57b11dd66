# expect: duplicate_key.yaml:5:1: methods: duplicate key
sweeps:
  - {drag: linear, c: [0.01]}
methods: {collocation: {}}
methods: {indirect: {}}
