# expect: 7:7 unknown key 'shpe' .* did you mean 'shape'
neurosim: 1
name: bad
processes:
  p:
    groups:
      a: {shpe: [2, 1]}
