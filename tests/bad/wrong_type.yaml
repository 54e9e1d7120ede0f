# expect: 7:28 processes.p.groups.a.neuron.persistence: .*number
neurosim: 1
processes:
  p:
    groups:
      a:
        neuron: {persistence: fast, type: linear_threshold}
