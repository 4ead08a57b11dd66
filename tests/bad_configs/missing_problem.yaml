# expect: <top>: missing required key 'problem'
sweeps: [{drag: linear, c: [0.01]}]
methods: {collocation: {}}
