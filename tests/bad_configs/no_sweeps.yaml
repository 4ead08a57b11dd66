# expect: sweeps: empty sweep: expected at least one {drag, c} entry
sweeps: []
methods: {collocation: {}}
