# expect: 3:1 unknown key 'conections'.*did you mean 'connections'
neurosim: 1
conections: []
