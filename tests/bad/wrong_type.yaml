# expect: 7:31 processes.p.groups.a.neuron.persistence: .*number
neurosim: 1
processes:
  p:
    groups:
      a:
        neuron: {persistence: fast, type: linear_threshold}
