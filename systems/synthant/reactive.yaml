# Reactive layer of the SyntheticAnt (docs/model.md §1.2): collision avoidance, chemosearch, homing
# along the path-integration home vector and exploration, arbitrated by inhibition.
#
# Motor group (world.yaml): [forward, backward, left, right]; v = v_max (f - b),
# omega = omega_max (l - r). Every behaviour writes turn rates into motor left/right; the
# arbitration is subsumption expressed as inhibition between behaviours:
#
#   avoid_on  --| chemo_turn, home_turn, explore_turn      (highest priority)
#   chemo_on  --| home_turn, explore_turn
#   homing    --| explore_turn
#
# so exploration only drives the motor when nothing else does. All gate cells are steep
# sigmoids (0 or 1); the inhibitory weights (5) exceed anything a turn cell can hold.
processes:
  reactive:
    groups:
      cruise:
        shape: 1
        doc: "constant 1: the forward drive, and the bias of the homing gate"
        neuron: {type: random_spike, probability: 1.0, spike_amplitude: 1.0}
      avoid_on:
        shape: 1
        doc: >-
          1 when a front ray (0, 45, 90, 270, 315 deg) reads more than 0.2, i.e. an object
          closer than 0.08 m with the 0.10 m range (docs/model.md §1.2, §10: the front five rays)
        neuron: {type: sigmoid, midpoint: 0.15, slope: 15.0}
      avoid_turn:
        shape: [2, 1]
        doc: >-
          [left, right]: turn away from the nearer side; straight ahead turns left. The two
          cells inhibit each other and persist, so a symmetric reading (a corner) still gives
          one decisive turn that lasts until the way is free (docs/model.md §10: keep the last sign)
        neuron: {type: linear_threshold, persistence: 0.5, clip: true, vm_min: -1.0, vm_max: 1.0}
      chemo_on:
        shape: 1
        doc: "1 when the mean odour exceeds C_det = 0.05 (sum of the pair > 0.1)"
        neuron: {type: sigmoid, midpoint: 0.1, slope: 15.0}
      chemo_turn:
        shape: [2, 1]
        doc: "tropotaxis: left = k (C_L - C_R), right = k (C_R - C_L), rectified"
        neuron: {type: linear_threshold}
      explore_noise:
        shape: [2, 1]
        doc: "turn triggers of the random walk, about one per second and side"
        neuron: {type: random_spike, probability: 0.03, spike_amplitude: 1.0}
      explore_turn:
        shape: [2, 1]
        doc: "turning bouts decaying with persistence 0.92 (~20 deg per trigger)"
        neuron: {type: linear_threshold, persistence: 0.92, clip: true, vm_min: 0.0, vm_max: 1.0}
      homing:
        shape: 1
        doc: "1 enables homing along the PI home vector (off: the experiments end at the feeder)"
        neuron: {type: random_spike, probability: 0.0, spike_amplitude: 1.0}
      home_turn:
        shape: [2, 1]
        doc: "steering towards the nest, gated: (steer + 100 homing - 100) rectified"
        neuron: {type: linear_threshold}

connections:
  # --- avoidance: proximity -> turn away, slow down --------------------------------------
  - name: front_rays
    source: prox
    target: avoid_on
    pattern: {type: tuples, tuples: [{source: [[1, 1], [2, 1], [3, 1], [7, 1], [8, 1]],
                                      target: [[1, 1]]}]}
  # turn away from the side that reads more: left <- right-side rays minus left-side rays
  # and vice versa (post x pre: rows [left, right], columns rays 0..315 deg); ray 0 (ahead)
  # counts for the right side, so an obstacle dead ahead turns the robot left
  - name: rays_to_turn
    source: prox
    target: avoid_turn
    weights: [[4.0, 0.0, 0.0, 0.0, 0.0, 0.0, 4.0, 6.0],
              [0.0, 6.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0]]
  - name: rays_against_turn
    source: prox
    target: avoid_turn
    kind: inhibitory
    weights: [[0.0, 6.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
              [4.0, 0.0, 0.0, 0.0, 0.0, 0.0, 4.0, 6.0]]
  # a symmetric reading (facing into a corner) cancels out: avoid_on then biases the turn
  # to the left, and the two cells inhibit each other, so one turn wins and lasts
  - {name: avoid_bias, source: avoid_on, target: avoid_turn,
     pattern: {type: tuples, tuples: [{source: [[1, 1]], target: [[1, 1]]}]}}
  - {name: avoid_compete, source: avoid_turn, target: avoid_turn, kind: inhibitory,
     weights: [[0.0, 2.0], [2.0, 0.0]]}
  - {name: blocked_ahead, source: prox, target: motor, kind: inhibitory,
     synapse: {type: fixed, weight: 3.0},
     pattern: {type: tuples, tuples: [{source: [[1, 1]], target: [[1, 1]]}]}}
  - {name: avoid_steer, source: avoid_turn, target: motor, pattern: {type: tuples, tuples: [
       {source: [[1, 1]], target: [[3, 1]]}, {source: [[2, 1]], target: [[4, 1]]}]}}
  - {name: forward, source: cruise, target: motor,
     pattern: {type: tuples, tuples: [{source: [[1, 1]], target: [[1, 1]]}]}}
  - {name: avoid_slows, source: avoid_on, target: motor, kind: inhibitory,
     synapse: {type: fixed, weight: 0.7},
     pattern: {type: tuples, tuples: [{source: [[1, 1]], target: [[1, 1]]}]}}

  # --- chemosearch: tropotaxis up the odour gradient ------------------------------------
  - {name: odour_level, source: odour, target: chemo_on}
  - {name: odour_same_side, source: odour, target: chemo_turn, weights: [[20.0, 0.0], [0.0, 20.0]]}
  - {name: odour_other_side, source: odour, target: chemo_turn, kind: inhibitory,
     weights: [[0.0, 20.0], [20.0, 0.0]]}
  - {name: chemo_steer, source: chemo_turn, target: motor, pattern: {type: tuples, tuples: [
       {source: [[1, 1]], target: [[3, 1]]}, {source: [[2, 1]], target: [[4, 1]]}]}}

  # --- homing: the steering cells of pi.yaml, gated by `homing` --------------------------
  - {name: steer_left_sum, source: steer_left, target: home_turn,
     pattern: {type: foreach, source: all, target: {points: [[1, 1]]}}}
  - {name: steer_right_sum, source: steer_right, target: home_turn,
     pattern: {type: foreach, source: all, target: {points: [[2, 1]]}}}
  - {name: homing_gate, source: homing, target: home_turn, synapse: {type: fixed, weight: 100.0}}
  - {name: homing_bias, source: cruise, target: home_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 100.0}}
  - {name: home_steer, source: home_turn, target: motor, pattern: {type: tuples, tuples: [
       {source: [[1, 1]], target: [[3, 1]]}, {source: [[2, 1]], target: [[4, 1]]}]}}

  # --- exploration: a correlated random walk ---------------------------------------------
  - {name: explore_triggers, source: explore_noise, target: explore_turn, pattern: one_to_one,
     synapse: {type: fixed, weight: 0.5}}
  - {name: explore_steer, source: explore_turn, target: motor, synapse: {type: fixed, weight: 0.8},
     pattern: {type: tuples, tuples: [
       {source: [[1, 1]], target: [[3, 1]]}, {source: [[2, 1]], target: [[4, 1]]}]}}

  # --- subsumption -----------------------------------------------------------------------
  - {name: avoid_over_chemo, source: avoid_on, target: chemo_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 5.0}}
  - {name: avoid_over_home, source: avoid_on, target: home_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 5.0}}
  - {name: avoid_over_explore, source: avoid_on, target: explore_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 5.0}}
  - {name: chemo_over_home, source: chemo_on, target: home_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 5.0}}
  - {name: chemo_over_explore, source: chemo_on, target: explore_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 5.0}}
  - {name: homing_over_explore, source: homing, target: explore_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 5.0}}
