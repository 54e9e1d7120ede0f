# expect: 7:16 has no state 'actt'
neurosim: 1
processes:
  p:
    groups: {a: {shape: 2}}
record:
  groups: {a: [actt]}
