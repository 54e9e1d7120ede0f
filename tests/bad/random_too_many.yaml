# expect: 8:14 count 5 exceeds
neurosim: 1
processes:
  p:
    groups: {a: {shape: 3}, b: {shape: 3}}
connections:
  - source: a
    pattern: {type: one_to_one}
    arborization: {type: random, count: 5}
    target: b
