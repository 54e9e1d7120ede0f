# expect: 10:14 weights have shape \[2, 3\]; expected \[2, 2\]
neurosim: 1
processes:
  p:
    groups:
      a: {shape: 2}
      b: {shape: 2}
connections:
  - source: a
    weights: [[1, 2, 3], [4, 5, 6]]
    target: b
