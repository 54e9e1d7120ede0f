# expect: 7:11 unknown key 'shpe'.*did you mean 'shape'
neurosim: 1
name: bad
processes:
  p:
    groups:
      a: {shpe: [2, 1]}
