# expect: 4:5 YAML syntax
neurosim: 1
name: [unclosed
seed: 3
