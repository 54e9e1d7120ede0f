# expect: 3:12 file not found
neurosim: 1
include: [nothere.yaml]
