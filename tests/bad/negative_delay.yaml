# expect: 10:36 value.*greater than or equal to 0
neurosim: 1
processes:
  p:
    groups:
      a: {shape: 2}
      b: {shape: 2}
connections:
  - {source: a, target: b,
     delay: {type: uniform, value: -3}}
