# Hebbian association (IQR's synapseHebbian rule, w <- w + lrate * post * pre).
#
# A "cue" pattern and a "target" pattern are presented together for the first 100 ticks
# (training): the Hebbian connection cue -> target learns the outer product of the two. Then the
# target's teaching input is switched off and the cue alone recalls the target pattern through
# the learned weights (recall, ticks 150-250). Weights are bounded by w_max so that learning
# saturates instead of growing without limit.
neurosim: 1
name: hebbian_association
ticks: 300
seed: 2
processes:
  net:
    groups:
      cue:
        shape: [6, 1]
        neuron: {type: linear_threshold}
      teacher:
        shape: [6, 1]
        neuron: {type: linear_threshold}
      target:
        shape: [6, 1]
        neuron: {type: linear_threshold, clip: true, vm_min: 0.0, vm_max: 1.0}
connections:
  - name: teach
    source: teacher
    target: target
    pattern: {type: one_to_one}
    synapse: {type: fixed, weight: 1.0}
  - name: association
    source: cue
    target: target
    pattern: {type: all_to_all}
    synapse: {type: hebbian, learning_rate: 0.02, w_max: 0.5}
stimuli:
  - {group: cue, mode: clamp, values: [1, 0, 1, 0, 0, 0], from_tick: 0, to_tick: 99}
  - {group: teacher, mode: clamp, values: [0, 0, 0, 1, 0, 1], from_tick: 0, to_tick: 99}
  - {group: cue, mode: clamp, values: 0.0, from_tick: 100, to_tick: 149}
  - {group: teacher, mode: clamp, values: 0.0, from_tick: 100}
  - {group: cue, mode: clamp, values: [1, 0, 1, 0, 0, 0], from_tick: 150, to_tick: 250}
  - {group: cue, mode: clamp, values: 0.0, from_tick: 251}
record:
  groups:
    cue: [act]
    target: [act]
  connections:
    association: [weight]
