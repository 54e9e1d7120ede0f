# expect: 9:25 no group named 'bb' .*did you mean 'b'
neurosim: 1
processes:
  p:
    groups:
      a: {shape: 2}
      b: {shape: 2}
connections:
  - {source: a, target: bb}
