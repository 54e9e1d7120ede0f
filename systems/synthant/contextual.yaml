# Contextual layer of the SyntheticAnt (docs/model.md §1.5, §1.6, §3): the synthant.contextual module
# (STM/LTM of landmark segments, reliability by expectation reinforcement, memory answer,
# Lévy search; models/synthant/contextual/) and three steering circuits that turn its
# target vectors into motor turns, arbitrated by inhibition on top of reactive.yaml.
#
# The module writes three targets in the home_vec code of pi.yaml (h_j = D cos(phi_T - phi_j),
# D the distance to the target, phi_T its direction in the PI frame), each with a 0/1 gate:
#   memory_target / memory_on   MEMORY_GUIDED: the mode of the memory answer (eqs. 1-10)
#   vector_target / vector_on   VECTOR_GUIDED: G_goal - position, the stored nest->feeder vector
#   search_target / search_on   LEVY_SEARCH:   the current anchor of the modified Lévy walk
# Route noise (docs/model.md §1.6, synthant.route_noise) turns the memory and vector targets on their way
# to the steering: h'_j = cos n h_j - sin n h_(j+2) (h_(j+2) = D sin(phi_T - phi_j)), products
# with the module's [cos n, sin n]; the search target is steered as it is.
# Each target is steered to exactly as homing is in pi.yaml / reactive.yaml:
#   X_target --> X_steer_left  (product, gated by compass_(j-2)): sum = 2 D sin(phi_T - theta)
#            --> X_steer_right (product, gated by compass_(j+2)): sum = 2 D sin(theta - phi_T)
#   X_turn = [sum left, sum right] + 100 X_on - 100 (cruise bias), rectified --> motor l / r
# so a target to the left turns left, one to the right turns right, and a target ahead
# (sin = 0) drives straight on; a gate at 0 leaves the turn cells at <= 2 D - 100 < 0, silent.
#
# Mode arbitration (docs/model.md §1.6: AVOID > FEEDER_APPROACH > LEVY_SEARCH > MEMORY_GUIDED >
# VECTOR_GUIDED > EXPLORE), subsumption as inhibition, as in reactive.yaml:
#   avoid_on  --| search_turn, memory_turn, vector_turn
#   chemo_on  --| search_turn, memory_turn, vector_turn     (odour approach, C >= C_det)
#   search_on --| memory_turn, vector_turn
#   memory_on --| vector_turn
#   search_on, memory_on, vector_on --| explore_turn        (any guidance silences the walk)
# (avoid_on and chemo_on already inhibit explore_turn in reactive.yaml.)
# Weights: a turn cell holds at most 2 D <= 2 x 4.25 m (the arena's diagonal) = 8.5 once its
# gate is open, so the arbitration weights are 10: a higher mode zeroes a lower one's turn
# whatever its target. explore_turn is clipped to [0, 1], so 5 silences it (as in reactive).
# Forward drive stays the reactive layer's (cruise -> motor forward, slowed by avoid_on).
# The same priorities, as gates on the gates, make `behaviour`: one cell per mode, on when its
# gate is on and no higher one is; the contextual module records it as /modules/contextual/mode.
#
# Timing: module outputs reach their groups one tick later; the products read target and
# compass of the same tick, the turn cells one tick after that: 3 ticks (0.1 s) from a new
# search target to the wheels, the same latency as homing, 4 for the turned memory and vector
# targets.
processes:
  contextual:
    module:
      type: synthant.contextual
      # docs/model.md §10 defaults (memory, search; see the module), with one choice among the spec's
      # options: the Lévy search loops (levy_mode: loop, §3.2: each excursion goes out l/2
      # from the anchor and returns, Reynolds 2008 for Cataglyphis), so that the search stays
      # on its anchor, which walks back towards the nest. What it costs and gains, measured:
      # docs/reproduction/notes.md. `--set processes.contextual.module.params.search.levy_mode=walk`
      # gives the straight flights back.
      # A low-confidence search lasts at most three windows of its theta (F5's option, §10.1):
      # "the duration of the Lévy walk ... linearly decreases with the confidence in the
      # landmark", and theta = theta_lc (1 - r/r_low) already does. Without the cap a restored
      # landmark confirmed once per run searched as long in run 24 (theta 1 s) as in run 23
      # (2.6 s), until the anchor reached familiar landmarks.
      # A low-confidence search is anchored at the landmark, not at the robot 0.3 m before it:
      # "a low intensity search at the low confidence landmark" (Fig. 8G).
      params:
        search: {levy_mode: loop, lc_max_windows: 3}
        lc_origin: landmark
      inputs:
        encounter_id: encounter_id     # adaptive.yaml: identity channel of each encounter
        encounter_size: encounter_size # its apparent size at onset (range code)
        encounter_bearing: encounter_bearing  # its egocentric sector profile at onset
        hda_local: hda_local           # pi.yaml: B, displacement since the last encounter
        hda_global: hda_global         # pi.yaml: G, the PI position
        contact: contact               # world.yaml: [nest, feeder]; the feeder edge stores
                                       # a goal run (it arrives in the closing tick)
        odour_on: chemo_on             # reactive.yaml: FEEDER_APPROACH pre-empts the search
        behaviour: behaviour           # below: the winning gate, recorded as `mode`
        onset_compass: onset_compass   # below: heading and position of the image that
        onset_hda_global: onset_hda_global  # an encounter edge of this tick latched
      outputs:
        memory_target: memory_target
        memory_on: memory_on
        vector_target: vector_target
        vector_on: vector_on
        search_target: search_target
        search_on: search_on
        confidence: confidence
        answer: answer
    groups:
      # --- module outputs ------------------------------------------------------------------
      # target codes take negative values (D cos < 0 away from the target): threshold -1e9
      # lets them through unchanged, as home_vec in pi.yaml
      memory_target:
        shape: [8, 1]
        doc: "memory-guided target T relative to the position, D cos(phi_T - phi_j)"
        neuron: {type: linear_threshold, threshold: -1.0e9}
        reset: episode
      memory_on:
        shape: 1
        doc: "1 while the memory has an answer in this run (a recall with a mode)"
        neuron: {type: linear_threshold}
        reset: episode
      vector_target:
        shape: [8, 1]
        doc: "G_goal - position: the stored nest->feeder vector from here, D cos(phi - phi_j)"
        neuron: {type: linear_threshold, threshold: -1.0e9}
        reset: episode
      vector_on:
        shape: 1
        doc: "1 once the LTM holds a sequence (from the run after the first feeder contact)"
        neuron: {type: linear_threshold}
        reset: episode
      search_target:
        shape: [8, 1]
        doc: "the Lévy search's target vector (towards its current anchor / step end)"
        neuron: {type: linear_threshold, threshold: -1.0e9}
        reset: episode
      search_on:
        shape: 1
        doc: "1 while the modified Lévy search is active"
        neuron: {type: linear_threshold}
        reset: episode
      confidence:
        shape: 1
        doc: "the search's con while it runs, else the mean reliability r of the seen identities"
        neuron: {type: linear_threshold}
      answer:
        shape: [20, 36]
        doc: >-
          memory answer density (eqs. 1-10) at the last recall: x = distance bin k (20),
          y = angle bin a (36, 10 deg each); module index a * 20 + k is this row-major cell
        neuron: {type: linear_threshold}

      # --- steering: memory ----------------------------------------------------------------
      memory_turned_cos:
        shape: [8, 1]
        doc: "memory_target_j * cos n: the route-noise turn, first term"
        neuron: {type: synthant.product}
      memory_turned_sin:
        shape: [8, 1]
        doc: "memory_target_(j+2) * sin n: the route-noise turn, second term (subtracted)"
        neuron: {type: synthant.product}
      memory_steer_left:
        shape: [8, 1]
        doc: "(turned memory target)_j * compass_(j-2): sums to 2 D sin(phi_T + n - theta)"
        neuron: {type: synthant.product}
      memory_steer_right:
        shape: [8, 1]
        doc: "(turned memory target)_j * compass_(j+2): sums to 2 D sin(theta - phi_T - n)"
        neuron: {type: synthant.product}
      memory_turn:
        shape: [2, 1]
        doc: "[left, right] towards the memory target, gated: (drive + 100 memory_on - 100)+"
        neuron: {type: linear_threshold}
      # --- steering: vector ----------------------------------------------------------------
      vector_turned_cos:
        shape: [8, 1]
        doc: "vector_target_j * cos n: the route-noise turn, first term"
        neuron: {type: synthant.product}
      vector_turned_sin:
        shape: [8, 1]
        doc: "vector_target_(j+2) * sin n: the route-noise turn, second term (subtracted)"
        neuron: {type: synthant.product}
      vector_steer_left:
        shape: [8, 1]
        doc: "(turned vector target)_j * compass_(j-2): the left drive towards the stored feeder"
        neuron: {type: synthant.product}
      vector_steer_right:
        shape: [8, 1]
        doc: "(turned vector target)_j * compass_(j+2): the right drive towards the feeder"
        neuron: {type: synthant.product}
      vector_turn:
        shape: [2, 1]
        doc: "[left, right] towards G_goal, gated: (drive + 100 vector_on - 100)+"
        neuron: {type: linear_threshold}
      # --- steering: search ----------------------------------------------------------------
      search_steer_left:
        shape: [8, 1]
        doc: "search_target_j * compass_(j-2): the left drive of the Lévy search"
        neuron: {type: synthant.product}
      search_steer_right:
        shape: [8, 1]
        doc: "search_target_j * compass_(j+2): the right drive of the Lévy search"
        neuron: {type: synthant.product}
      search_turn:
        shape: [2, 1]
        doc: "[left, right] towards the search target, gated: (drive + 100 search_on - 100)+"
        neuron: {type: linear_threshold}
      search_steer_ahead:
        shape: [8, 1]
        doc: "search_target_j * compass_j: sums to 2 |T| cos(phi_T - theta), + ahead, - behind"
        neuron: {type: synthant.product}
      search_behind:
        shape: 1
        doc: >-
          -2 |T| cos(phi_T - theta) = -cos (|T| = 0.5 m), passed from 0.7 on: the search
          target lies within 45 deg of straight behind, where the sin drive is too weak to
          turn; it turns the robot left, round to the target
        neuron: {type: linear_threshold, threshold: 0.7}
      # --- round an obstacle dead ahead on the guidance's side ------------------------------
      # reactive.yaml turns left at an obstacle dead ahead. Next to a block on the lower wall,
      # met from the nest's side with the target beyond it, left is down the block's face into
      # the corner with the wall, where avoidance and guidance took turns for up to 40 s
      # (docs/model.md §1.2). With guidance in charge the robot goes round on its target's side.
      guide_right:
        shape: 1
        doc: >-
          the side the guidance in charge turns to (vm +1 right, -1 left; act = vm from 0.5,
          i.e. 1 for right), held ~0.75 s after the turn cells fall silent (persistence 0.97)
          and as long as an avoidance turns right
        neuron: {type: linear_threshold, persistence: 0.97, clip: true, vm_min: -1.0,
                 vm_max: 1.0, threshold: 0.5}
        reset: episode
      ahead_right:
        shape: 1
        doc: >-
          (ray 0 + avoid_on / 8) * guide_right: swaps the left-turn push of an obstacle dead
          ahead, and the left bias of a symmetric reading, for the same push to the right
        neuron: {type: synthant.product}
      # --- the pose of an encounter's onset image ------------------------------------------
      # encounter_id rises 5 ticks after the camera group shows the onset image (adaptive.yaml);
      # that image, the compass of the same tick and hda_global one tick later show one pose.
      # Delayed copies bring that pose to the module with the edge, so p_obs combines range and
      # bearing with the heading and position they were seen from (a turn at 2 rad/s moves the
      # heading by 19 deg in 5 ticks).
      onset_compass:
        shape: [8, 1]
        doc: "compass of 5 ticks ago: the heading of the image behind this tick's encounter edges"
        neuron: {type: linear_threshold}
        reset: episode
      onset_hda_global:
        shape: [8, 1]
        doc: "hda_global of 4 ticks ago: the position of that image"
        neuron: {type: linear_threshold}
        reset: episode
      # --- the arbitration's outcome ---------------------------------------------------------
      behaviour:
        shape: [6, 1]
        doc: "winning gate, one-hot: [avoid, feeder approach, search, memory, vector, explore]"
        # cell m: gate_m - 2 sum(higher gates) >= 0.5 (explore: the constant cruise as gate)
        neuron: {type: integrate_fire, threshold: 0.5}
        reset: episode
  route_noise:
    module:
      type: synthant.route_noise     # OU noise on the commanded heading (docs/model.md §1.6)
      outputs: {heading_noise: heading_noise}
    groups:
      heading_noise:
        shape: [2, 1]
        doc: "[cos n, sin n] of the route noise n (signed: threshold -1e9)"
        neuron: {type: linear_threshold, threshold: -1.0e9}

connections:
  # the onset pose: a connection of delay d reaches its target d + 1 ticks later
  - {name: compass_to_onset, source: compass, target: onset_compass, pattern: one_to_one,
     delay: {type: uniform, value: 4}}
  - {name: position_to_onset, source: hda_global, target: onset_hda_global, pattern: one_to_one,
     delay: {type: uniform, value: 3}}

  # ======================================================================================
  # memory: target -> compass-gated products -> gated turn -> motor
  # ======================================================================================
  - {name: memory_to_cos, source: memory_target, target: memory_turned_cos, pattern: one_to_one}
  - {name: noise_cos_to_memory, source: heading_noise, target: memory_turned_cos,
     kind: modulatory, pattern: {type: foreach, source: {points: [[1, 1]]}, target: all}}
  - {name: noise_sin_to_memory, source: heading_noise, target: memory_turned_sin,
     kind: modulatory, pattern: {type: foreach, source: {points: [[2, 1]]}, target: all}}
  - {name: memory_turned_left, source: memory_turned_cos, target: memory_steer_left,
     pattern: one_to_one}
  - {name: memory_turned_left_sin, source: memory_turned_sin, target: memory_steer_left,
     kind: inhibitory, pattern: one_to_one}
  - {name: memory_turned_right, source: memory_turned_cos, target: memory_steer_right,
     pattern: one_to_one}
  - {name: memory_turned_right_sin, source: memory_turned_sin, target: memory_steer_right,
     kind: inhibitory, pattern: one_to_one}
  # the compass gates the products shifted by a quarter turn (2 cells), as in pi.yaml:
  # left_j <- compass_(j-2), right_j <- compass_(j+2)  (post x pre)
  - name: memory_compass_left
    source: compass
    target: memory_steer_left
    kind: modulatory
    weights: &compass_minus_2
      - [0, 0, 0, 0, 0, 0, 1, 0]
      - [0, 0, 0, 0, 0, 0, 0, 1]
      - [1, 0, 0, 0, 0, 0, 0, 0]
      - [0, 1, 0, 0, 0, 0, 0, 0]
      - [0, 0, 1, 0, 0, 0, 0, 0]
      - [0, 0, 0, 1, 0, 0, 0, 0]
      - [0, 0, 0, 0, 1, 0, 0, 0]
      - [0, 0, 0, 0, 0, 1, 0, 0]
  - name: memory_compass_right
    source: compass
    target: memory_steer_right
    kind: modulatory
    weights: &compass_plus_2
      - [0, 0, 1, 0, 0, 0, 0, 0]
      - [0, 0, 0, 1, 0, 0, 0, 0]
      - [0, 0, 0, 0, 1, 0, 0, 0]
      - [0, 0, 0, 0, 0, 1, 0, 0]
      - [0, 0, 0, 0, 0, 0, 1, 0]
      - [0, 0, 0, 0, 0, 0, 0, 1]
      - [1, 0, 0, 0, 0, 0, 0, 0]
      - [0, 1, 0, 0, 0, 0, 0, 0]
  # memory_target_(j+2) -> memory_turned_sin_j (post x pre: row j has its 1 in column j + 2)
  - {name: memory_to_sin, source: memory_target, target: memory_turned_sin,
     weights: *compass_plus_2}
  # the 8 products of each side sum into one turn cell
  - {name: memory_left_sum, source: memory_steer_left, target: memory_turn,
     pattern: {type: foreach, source: all, target: {points: [[1, 1]]}}}
  - {name: memory_right_sum, source: memory_steer_right, target: memory_turn,
     pattern: {type: foreach, source: all, target: {points: [[2, 1]]}}}
  # gate: +100 memory_on - 100 cruise, so the turn cells pass the drive only while memory_on
  - {name: memory_gate, source: memory_on, target: memory_turn, synapse: {type: fixed, weight: 100.0}}
  - {name: memory_bias, source: cruise, target: memory_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 100.0}}
  - {name: memory_steer, source: memory_turn, target: motor, pattern: {type: tuples, tuples: [
       {source: [[1, 1]], target: [[3, 1]]}, {source: [[2, 1]], target: [[4, 1]]}]}}

  # ======================================================================================
  # vector: the same circuit on G_goal - position
  # ======================================================================================
  - {name: vector_to_cos, source: vector_target, target: vector_turned_cos, pattern: one_to_one}
  - {name: vector_to_sin, source: vector_target, target: vector_turned_sin,
     weights: *compass_plus_2}
  - {name: noise_cos_to_vector, source: heading_noise, target: vector_turned_cos,
     kind: modulatory, pattern: {type: foreach, source: {points: [[1, 1]]}, target: all}}
  - {name: noise_sin_to_vector, source: heading_noise, target: vector_turned_sin,
     kind: modulatory, pattern: {type: foreach, source: {points: [[2, 1]]}, target: all}}
  - {name: vector_turned_left, source: vector_turned_cos, target: vector_steer_left,
     pattern: one_to_one}
  - {name: vector_turned_left_sin, source: vector_turned_sin, target: vector_steer_left,
     kind: inhibitory, pattern: one_to_one}
  - {name: vector_turned_right, source: vector_turned_cos, target: vector_steer_right,
     pattern: one_to_one}
  - {name: vector_turned_right_sin, source: vector_turned_sin, target: vector_steer_right,
     kind: inhibitory, pattern: one_to_one}
  - {name: vector_compass_left, source: compass, target: vector_steer_left, kind: modulatory,
     weights: *compass_minus_2}
  - {name: vector_compass_right, source: compass, target: vector_steer_right, kind: modulatory,
     weights: *compass_plus_2}
  - {name: vector_left_sum, source: vector_steer_left, target: vector_turn,
     pattern: {type: foreach, source: all, target: {points: [[1, 1]]}}}
  - {name: vector_right_sum, source: vector_steer_right, target: vector_turn,
     pattern: {type: foreach, source: all, target: {points: [[2, 1]]}}}
  - {name: vector_gate, source: vector_on, target: vector_turn, synapse: {type: fixed, weight: 100.0}}
  - {name: vector_bias, source: cruise, target: vector_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 100.0}}
  - {name: vector_steer, source: vector_turn, target: motor, pattern: {type: tuples, tuples: [
       {source: [[1, 1]], target: [[3, 1]]}, {source: [[2, 1]], target: [[4, 1]]}]}}

  # ======================================================================================
  # search: the same circuit on the Lévy search's target
  # ======================================================================================
  - {name: search_to_left, source: search_target, target: search_steer_left, pattern: one_to_one}
  - {name: search_to_right, source: search_target, target: search_steer_right, pattern: one_to_one}
  - {name: search_compass_left, source: compass, target: search_steer_left, kind: modulatory,
     weights: *compass_minus_2}
  - {name: search_compass_right, source: compass, target: search_steer_right, kind: modulatory,
     weights: *compass_plus_2}
  - {name: search_left_sum, source: search_steer_left, target: search_turn,
     pattern: {type: foreach, source: all, target: {points: [[1, 1]]}}}
  - {name: search_right_sum, source: search_steer_right, target: search_turn,
     pattern: {type: foreach, source: all, target: {points: [[2, 1]]}}}
  - {name: search_gate, source: search_on, target: search_turn, synapse: {type: fixed, weight: 100.0}}
  - {name: search_bias, source: cruise, target: search_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 100.0}}
  - {name: search_steer, source: search_turn, target: motor, pattern: {type: tuples, tuples: [
       {source: [[1, 1]], target: [[3, 1]]}, {source: [[2, 1]], target: [[4, 1]]}]}}
  # A target behind: the sin drive 2 |T| sin(phi_T - theta) vanishes there, so a robot that had
  # passed a flight's end (a loop's excursion ends inside the turning circle, v0 / omega_max =
  # 0.075 m) drove straight on, away from its anchor, e.g. into the feeder's odour. Within 45
  # deg of straight behind the robot turns left at full rate until the target is no longer
  # behind; the sin drive then steers it in.
  - {name: search_to_ahead, source: search_target, target: search_steer_ahead, pattern: one_to_one}
  - {name: search_compass_ahead, source: compass, target: search_steer_ahead, kind: modulatory,
     pattern: one_to_one}
  - {name: search_ahead_sum, source: search_steer_ahead, target: search_behind, kind: inhibitory,
     pattern: {type: foreach, source: all, target: all}}
  - {name: search_behind_left, source: search_behind, target: search_turn,
     pattern: {type: foreach, source: all, target: {points: [[1, 1]]}},
     synapse: {type: fixed, weight: 2.0}}
  - {name: search_behind_not_right, source: search_behind, target: search_turn, kind: inhibitory,
     pattern: {type: foreach, source: all, target: {points: [[2, 1]]}},
     synapse: {type: fixed, weight: 2.0}}

  # --- round an obstacle dead ahead on the guidance's side ------------------------------
  # (post x pre: the turn cells are [left, right]; one of the three is active at a time)
  - {name: memory_side, source: memory_turn, target: guide_right, weights: [[-20.0, 20.0]]}
  - {name: vector_side, source: vector_turn, target: guide_right, weights: [[-20.0, 20.0]]}
  - {name: search_side, source: search_turn, target: guide_right, weights: [[-20.0, 20.0]]}
  # an avoidance turning right holds the side while the turn cells are silent (its first
  # tick still turns left: ahead_right is one synapse later than reactive.yaml's push)
  - {name: avoid_side, source: avoid_turn, target: guide_right, weights: [[0.0, 1.0]]}
  - {name: ahead_ray, source: prox, target: ahead_right,
     pattern: {type: tuples, tuples: [{source: [[1, 1]], target: [[1, 1]]}]}}
  - {name: ahead_bias, source: avoid_on, target: ahead_right, synapse: {type: fixed, weight: 0.125}}
  - {name: ahead_side, source: guide_right, target: ahead_right, kind: modulatory}
  # reactive.yaml's push is 4 ray0 (+1 bias) to the left, 4 ray0 against the right: 8 x mirrors it
  - {name: ahead_turns_right, source: ahead_right, target: avoid_turn,
     weights: [[0.0], [8.0]]}
  - {name: ahead_not_left, source: ahead_right, target: avoid_turn, kind: inhibitory,
     weights: [[8.0], [0.0]]}

  # ======================================================================================
  # arbitration (docs/model.md §1.6) by inhibition; 10 > 8.5, the most a gated turn cell can hold
  # ======================================================================================
  # AVOID over all guidance
  - {name: avoid_over_search, source: avoid_on, target: search_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 10.0}}
  - {name: avoid_over_memory, source: avoid_on, target: memory_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 10.0}}
  - {name: avoid_over_vector, source: avoid_on, target: vector_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 10.0}}
  # FEEDER_APPROACH (odour) over all guidance: tropotaxis takes the last stretch
  - {name: chemo_over_search, source: chemo_on, target: search_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 10.0}}
  - {name: chemo_over_memory, source: chemo_on, target: memory_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 10.0}}
  - {name: chemo_over_vector, source: chemo_on, target: vector_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 10.0}}
  # LEVY_SEARCH over memory and vector guidance
  - {name: search_over_memory, source: search_on, target: memory_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 10.0}}
  - {name: search_over_vector, source: search_on, target: vector_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 10.0}}
  # MEMORY_GUIDED over VECTOR_GUIDED
  - {name: memory_over_vector, source: memory_on, target: vector_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 10.0}}
  # any guidance over EXPLORE (explore_turn is clipped to [0, 1]: 5 silences it)
  - {name: search_over_explore, source: search_on, target: explore_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 5.0}}
  - {name: memory_over_explore, source: memory_on, target: explore_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 5.0}}
  - {name: vector_over_explore, source: vector_on, target: explore_turn, kind: inhibitory,
     synapse: {type: fixed, weight: 5.0}}

  # ======================================================================================
  # behaviour: the same priorities as gates of the gates (post x pre weights, column = the
  # one gate cell; rows [avoid, feeder approach, search, memory, vector, explore])
  # ======================================================================================
  - {name: avoid_wins, source: avoid_on, target: behaviour,
     weights: [[1.0], [0.0], [0.0], [0.0], [0.0], [0.0]]}
  - {name: avoid_over_lower, source: avoid_on, target: behaviour, kind: inhibitory,
     weights: [[0.0], [2.0], [2.0], [2.0], [2.0], [2.0]]}
  - {name: chemo_wins, source: chemo_on, target: behaviour,
     weights: [[0.0], [1.0], [0.0], [0.0], [0.0], [0.0]]}
  - {name: chemo_over_lower, source: chemo_on, target: behaviour, kind: inhibitory,
     weights: [[0.0], [0.0], [2.0], [2.0], [2.0], [2.0]]}
  - {name: search_wins, source: search_on, target: behaviour,
     weights: [[0.0], [0.0], [1.0], [0.0], [0.0], [0.0]]}
  - {name: search_over_lower, source: search_on, target: behaviour, kind: inhibitory,
     weights: [[0.0], [0.0], [0.0], [2.0], [2.0], [2.0]]}
  - {name: memory_wins, source: memory_on, target: behaviour,
     weights: [[0.0], [0.0], [0.0], [1.0], [0.0], [0.0]]}
  - {name: memory_over_lower, source: memory_on, target: behaviour, kind: inhibitory,
     weights: [[0.0], [0.0], [0.0], [0.0], [2.0], [2.0]]}
  - {name: vector_wins, source: vector_on, target: behaviour,
     weights: [[0.0], [0.0], [0.0], [0.0], [1.0], [0.0]]}
  - {name: vector_over_lower, source: vector_on, target: behaviour, kind: inhibitory,
     weights: [[0.0], [0.0], [0.0], [0.0], [0.0], [2.0]]}
  - {name: explore_by_default, source: cruise, target: behaviour,
     weights: [[0.0], [0.0], [0.0], [0.0], [0.0], [1.0]]}
