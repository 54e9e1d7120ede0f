# expect: 3:11 file not found
neurosim: 1
include: [nothere.yaml]
