# expect: 8:42 unknown key 'thershold'.*did you mean 'threshold'
neurosim: 1
processes:
  p:
    groups:
      a:
        shape: [2, 1]
        neuron: {type: linear_threshold, thershold: 0.5}
