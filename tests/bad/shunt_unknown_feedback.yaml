# expect: 9:39 no feedback input 'postactt'
neurosim: 1
processes:
  p:
    groups:
      a: {shape: 2}
      b: {shape: 2}
connections:
  - {source: a, target: b, feedback: {postactt: act}, synapse: {type: hebbian}}
