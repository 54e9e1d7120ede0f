# expect: 6:19 shape.*greater than or equal to 1
neurosim: 1
processes:
  p:
    groups:
      a: {shape: [-2, 1]}
