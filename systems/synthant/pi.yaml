# Path integration with heading-direction accumulator (HDA) cells (docs/model.md §1.3).
#
# N = 8 cells with preferred directions phi_j = 2 pi j / 8 (counter-clockwise from +x, the
# compass code of the arena). Each tick the arena's odometry_code delivers
# ds (1 + cos(theta_c - phi_j)) / 2; with exc_gain 2 an accumulator holds
#   a_j = L + sum ds cos(theta_c - phi_j)       (L: path length since the reset)
# and decodes to the displacement with (2/N) sum_j a_j u_j (the L term cancels).
processes:
  pi:
    groups:
      hda_global:
        shape: [8, 1]
        doc: "global HDA: displacement from the nest (reset at the nest, i.e. every episode)"
        neuron: {type: synthant.accumulator, exc_gain: 2.0}
        reset: episode
      hda_local:
        shape: [8, 1]
        doc: "local HDA: displacement since the last encounter (or the nest)"
        neuron: {type: synthant.accumulator, exc_gain: 2.0}
        reset: episode
      encounter_onset:
        shape: 1
        doc: "> 0 on the tick the contextual layer reads an encounter edge (encounter_start + 2)"
        neuron: {type: linear_threshold}
      home_vec:
        shape: [8, 1]
        doc: "home vector code: h_j = a_(j+4) - mean(a) = D cos(phi_home - phi_j)"
        neuron: {type: linear_threshold, threshold: -1.0e9}
      steer_left:
        shape: [8, 1]
        doc: "h_j * compass_(j-2): sums to 2 D sin(phi_home - theta), the left-turn drive"
        neuron: {type: synthant.product}
      steer_right:
        shape: [8, 1]
        doc: "h_j * compass_(j+2): sums to 2 D sin(theta - phi_home), the right-turn drive"
        neuron: {type: synthant.product}

connections:
  - {name: integrate_global, source: odometry_code, target: hda_global, pattern: one_to_one}
  - {name: integrate_local, source: odometry_code, target: hda_local, pattern: one_to_one}
  # the start of every encounter (adaptive.yaml, one cell per hue channel), delayed so that
  # hda_local empties on the tick after encounter_id rises: the contextual module reads B
  # on that edge, and the step of the reset tick is kept in the next B
  - {name: onset_on, source: encounter_start, target: encounter_onset,
     delay: {type: uniform, value: 1}}
  - {name: local_reset, source: encounter_onset, target: hda_local, kind: modulatory}
  # h_j = a_(j+4) - (1/8) sum_i a_i: post x pre, rows j, columns i
  - name: home_vector
    source: hda_global
    target: home_vec
    weights:
      - [-0.125, -0.125, -0.125, -0.125, 0.875, -0.125, -0.125, -0.125]
      - [-0.125, -0.125, -0.125, -0.125, -0.125, 0.875, -0.125, -0.125]
      - [-0.125, -0.125, -0.125, -0.125, -0.125, -0.125, 0.875, -0.125]
      - [-0.125, -0.125, -0.125, -0.125, -0.125, -0.125, -0.125, 0.875]
      - [0.875, -0.125, -0.125, -0.125, -0.125, -0.125, -0.125, -0.125]
      - [-0.125, 0.875, -0.125, -0.125, -0.125, -0.125, -0.125, -0.125]
      - [-0.125, -0.125, 0.875, -0.125, -0.125, -0.125, -0.125, -0.125]
      - [-0.125, -0.125, -0.125, 0.875, -0.125, -0.125, -0.125, -0.125]
  - {name: home_to_left, source: home_vec, target: steer_left, pattern: one_to_one}
  - {name: home_to_right, source: home_vec, target: steer_right, pattern: one_to_one}
  # the compass gates the products, shifted by a quarter turn (2 cells) either way:
  # steer_left_j <- compass_(j-2), steer_right_j <- compass_(j+2)
  - name: compass_left
    source: compass
    target: steer_left
    kind: modulatory
    weights:
      - [0, 0, 0, 0, 0, 0, 1, 0]
      - [0, 0, 0, 0, 0, 0, 0, 1]
      - [1, 0, 0, 0, 0, 0, 0, 0]
      - [0, 1, 0, 0, 0, 0, 0, 0]
      - [0, 0, 1, 0, 0, 0, 0, 0]
      - [0, 0, 0, 1, 0, 0, 0, 0]
      - [0, 0, 0, 0, 1, 0, 0, 0]
      - [0, 0, 0, 0, 0, 1, 0, 0]
  - name: compass_right
    source: compass
    target: steer_right
    kind: modulatory
    weights:
      - [0, 0, 1, 0, 0, 0, 0, 0]
      - [0, 0, 0, 1, 0, 0, 0, 0]
      - [0, 0, 0, 0, 1, 0, 0, 0]
      - [0, 0, 0, 0, 0, 1, 0, 0]
      - [0, 0, 0, 0, 0, 0, 1, 0]
      - [0, 0, 0, 0, 0, 0, 0, 1]
      - [1, 0, 0, 0, 0, 0, 0, 0]
      - [0, 1, 0, 0, 0, 0, 0, 0]
