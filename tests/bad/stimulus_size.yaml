# expect: 7:37 values must be one number or 3 numbers
neurosim: 1
processes:
  p:
    groups: {a: {shape: 3}}
stimuli:
  - {group: a, mode: clamp, values: [1, 2], to_tick: 4}
