# expect: 3:11 unknown plugin 'synthantt'
neurosim: 1
plugins: [synthantt]
