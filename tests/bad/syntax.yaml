# expect: 3:7 YAML syntax
neurosim: 1
name: [unclosed
seed: 3
