# expect: 6:18 shape.*greater than or equal to 1
neurosim: 1
processes:
  p:
    groups:
      a: {shape: 0}
