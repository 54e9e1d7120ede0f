# expect: 4:1 duplicate key 'name'
neurosim: 1
name: a
name: b
