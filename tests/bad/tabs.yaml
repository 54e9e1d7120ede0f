# expect: 3:1 tab character
neurosim: 1
	name: x
