# A delay line with mapped and arborized connectivity.
#
# A 4x1 "source" layer is mapped onto an 8x1 "line" (PatternMapped center: each source cell
# projects to the two line cells under it), and the line feeds a 1x1 "readout" through an
# all-cells arborization whose delay grows linearly with the distance to the projection point
# (FunLinear, 0..6 ticks). A single pulse on the source therefore reaches the readout spread out
# in time: the trace of readout.act is the delay profile of the arborization.
neurosim: 1
name: delay_line
ticks: 40
seed: 3
processes:
  line:
    groups:
      source:
        shape: [4, 1]
        neuron: {type: linear_threshold}
      line:
        shape: [8, 1]
        neuron: {type: linear_threshold}
      readout:
        shape: [1, 1]
        neuron: {type: linear_threshold}
connections:
  - name: fan_out
    source: source
    target: line
    pattern: {type: mapped, mode: center}
    arborization: {type: rect, width: 1, height: 1, direction: PF}
    delay: {type: uniform, value: 1}
    synapse: {type: fixed, weight: 1.0}
  - name: collect
    source: line
    target: readout
    pattern: {type: mapped, mode: center}
    arborization: {type: all}
    delay: {type: linear, min: 0, max: 6}
    synapse: {type: fixed, weight: 0.125}
stimuli:
  - {group: source, mode: clamp, values: [1, 1, 1, 1], from_tick: 2, to_tick: 2}
  - {group: source, mode: clamp, values: 0.0, from_tick: 3}
record:
  groups:
    source: [act]
    line: [act]
    readout: [act]
