# Winner-take-all ring of sigmoid cells.
#
# 24 sigmoid cells on a ring (a 24x1 lattice wrapped in x) excite their neighbours through a
# 3-wide receptive field and inhibit each other through a pooled inhibitory cell. Two bumps of
# input are clamped onto the input layer for the first 40 ticks, the one at cell 7 a little
# stronger than the one at cell 17; the ring keeps one bump, centred on cell 7, after the input
# is gone (self-sustained activity, the winner takes all).
neurosim: 1
name: wta_ring
dt: 0.0333
ticks: 300
seed: 1
processes:
  ring:
    groups:
      input:
        shape: [24, 1]
        neuron: {type: linear_threshold}
      ring:
        shape: [24, 1]
        topology: {type: rect, wrap_x: true}
        neuron: {type: sigmoid, persistence: 0.5, midpoint: 0.7, slope: 1.0}
      pool:
        shape: [1, 1]
        neuron: {type: linear_threshold, threshold: 0.0}
connections:
  - name: drive
    source: input
    target: ring
    pattern: {type: one_to_one}
    synapse: {type: fixed, weight: 1.0}
  - name: neighbours            # local excitation: each cell from itself and both neighbours
    source: ring
    target: ring
    pattern: {type: one_to_one}
    arborization: {type: rect, width: 3, height: 1}
    synapse: {type: fixed, weight: 0.6}
  - name: to_pool
    source: ring
    target: pool
    synapse: {type: fixed, weight: 0.25}
  - name: global_inhibition
    source: pool
    target: ring
    kind: inhibitory
    synapse: {type: fixed, weight: 1.0}
stimuli:
  - {group: input, mode: clamp, from_tick: 0, to_tick: 39,
     values: [0, 0, 0, 0, 0, 0, 0.6, 1.0, 0.6, 0, 0, 0, 0, 0, 0, 0, 0.5, 0.8, 0.5, 0, 0, 0, 0, 0]}
  - {group: input, mode: clamp, from_tick: 40, values: 0.0}
record:
  every: 1
  groups:
    ring: [act, vm]
    pool: [act]
    input: [act]
