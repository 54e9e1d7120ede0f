# expect: 6:26 unknown neuron type 'sigmod' \(did you mean 'sigmoid'
neurosim: 1
processes:
  p:
    groups:
      a: {neuron: {type: sigmod}}
