# expect: 6:29 unknown neuron type 'sigmod' \(did you mean 'sigmoid'
neurosim: 1
processes:
  p:
    groups:
      a: {neuron: {type: sigmod}}
