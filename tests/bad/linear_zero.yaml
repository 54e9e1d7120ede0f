# expect: 9:12 linear
neurosim: 1
processes:
  p:
    groups: {a: {shape: 3}, b: {shape: 3}}
connections:
  - source: a
    pattern: {type: one_to_one}
    delay: {type: linear, min: 0, max: 3}
    target: b
