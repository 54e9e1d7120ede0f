# expect: 6:58 persistence: .*greater than or equal to 0
neurosim: 1
processes:
  p:
    groups:
      a: {shape: 3, neuron: {type: sigmoid, persistence: -0.2}}
