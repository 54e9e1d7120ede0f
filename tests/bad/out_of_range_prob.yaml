# expect: 6:72 probability: .*less than or equal to 1
neurosim: 1
processes:
  p:
    groups:
      a: {shape: [3, 1], neuron: {type: linear_threshold, probability: 1.5}}
