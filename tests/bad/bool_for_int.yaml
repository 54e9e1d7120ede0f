# expect: 3:7 seed.*integer
neurosim: 1
seed: true
