# Adaptive layer of the SyntheticAnt (spec §1.4, §1.1, §5): landmark identity, apparent size
# (range), bearing and the encounter event, from the arena's colour camera, in built-in
# neuron types only.
#
# Input: cam_colour (world.yaml), 36 x 24 = [sector x, hue channel y]. Cell (s, k) is the sum
# over the landmark pixels p of sector s of c_k(h_p), a von Mises hue tuning (kappa 100)
# normalised over k: one landmark pixel adds exactly 1, and a landmark's mass sits in the
# 2-3 channels nearest its hue: 93.8 % + 2 x 3.1 % for a hue on a channel centre, 2 x 49.9 %
# between two, >= 96.9 % in the best pair of adjacent channels, >= 99.9 % in the best three.
# Channels are 15 deg of hue apart; arena A's hues are 36 deg = 2.4 channels apart, so a
# landmark puts 0.15 % of its mass into the three channels around a neighbour's hue (3 %
# around a neighbour's winning channel when the two winners are 2 channels apart). Hue noise
# (3 deg per landmark per tick) is already in the camera; nothing here adds more.
# Notation: m_k = sum_s cam(s, k), the mass of channel k; V_k = m_k + m_(k+1), a pair window;
# W_k = m_(k-1) + m_k + m_(k+1), a three-channel window; channels wrap (23 | 0).
#
# Outputs (names used by the rest of the model; channel groups are [1, 24], flat index =
# hue channel k, centred at k * 15 deg of hue):
#   identity       1 on the winning hue channel of each visible landmark, 0 elsewhere
#   landmark_size  W_k where identity_k: that landmark's size in pixels (2 deg each), the
#                  range code: rho = R / sin(size * 1 deg), R = 0.04 m
#   encounter      1 while the nearest landmark is within r_det = 0.30 m, with hysteresis
#   encounter_id   1 on the identity of the landmark of the current encounter
#   bearing        [36, 1], sectors: pixels of the encountered landmark per 10-deg sector
#                  (egocentric: sector 0 just clockwise of straight back, counter-clockwise
#                  on, 17 | 18 straddle ahead, 27 is 90 deg left); 0 without an encounter
#
# Latency, in ticks after the camera group (which shows the pose of the previous tick):
# encounter 2, encounter_id 3 (one after encounter), identity 3; the values of landmark_size
# and bearing are 1 and 2 ticks old (their windows), gated by identity, resp. switched on
# and off 3 ticks after encounter_id. A landmark that comes into view gets its identity
# after 27 ticks (0.9 s, see landmark_settled) and keeps it while it stays in view.
#
# Encounter geometry. A landmark of radius R = 0.04 m at centre distance d spans
# w(d) = 2 asin(R / d) / 2 deg pixel widths, and a pixel counts if its centre ray hits, so the
# count is floor(w) or ceil(w), depending on where the pixel grid falls:
#   w(r_det = 0.30)  = 7.66 px -> on at >= 8 px:  d in (R/sin 8 deg, R/sin 7 deg] = (0.287, 0.328]
#   w(r_det + 0.05)  = 6.56 px -> off at <= 6 px: d in (R/sin 7 deg, R/sin 6 deg] = (0.328, 0.383]
# Counts are integers, so "reaches 7.66" is ">= 8" and "below 6.56" is "<= 6": thresholds
# 7.5 (on) and 6.5 (hold) on the pair windows, halfway between the counts, which leaves room
# for the pair's 3.1 % loss: 8 px give >= 7.75, 7 px lie in [6.78, 7.0] (hold, no onset),
# 6 px give <= 6.0. At one distance the count varies by one pixel at most, so a count of 8
# cannot follow a count of 6 while the robot moves away: one pass is one on-period, with or
# without hue noise (the best pair of every hue holds >= 96.9 %). Pairs, not wider windows,
# so that no window spans the peaks of two landmarks 2.4 channels apart.
#
# Identity. hue_order compares neighbouring channels on leaky averages of their masses
# (P_k = [mbar_k >= mbar_(k+1)], ~20 ticks), hue_peak marks the local maxima (L_k = P_k and
# not P_(k-1): one comparator per pair, so a landmark whose mass splits evenly over two
# channels still has exactly one peak, and landmarks >= 2 channels apart keep one each).
# identity takes a peak once the landmark has been in view for 27 ticks (averaging ~20 hue
# samples: 3 deg noise -> ~0.7 deg), holds it while the peak stays within one channel (hue
# noise moves it by one at most), blocks its two neighbours, and lets go when the peak has
# gone. So the winner is the channel nearest the landmark's true hue unless that lies
# within ~1 deg of a channel boundary (then either; tested: 100 deg, 2.5 deg from the 6|7
# boundary, gives channel 7 on every pass), and it does not change during a pass.
#
# Every group but the bias resets between episodes (states and pending inputs), so the last
# image of one run (often an encounter near the feeder) never leaks into the next.
#
# Binary gates are integrate_fire cells with threshold 0.5 (a condition "x >= c" is wired as
# x - (c - 0.5) with a bias), so that they share one parameter set and run as one batch.
#
# Limits: landmarks < 2 channels (30 deg) apart in hue share a winner; two landmarks at the
# hold size or nearer during one encounter are both marked in encounter_id; landmark_size is
# W at the winner, >= 99.9 % of the pixel count, plus what a neighbour in hue leaks into the
# window: 3 % of its size at 2 channels, up to a third for a tick when hue noise (2 sigma)
# pushes it half a channel closer (the encounter's pairs do not see that leak).

processes:
  adaptive:
    groups:
      adaptive_bias:
        shape: 1
        doc: "constant 1: the thresholds of the gates, and the -200 of the gated copies"
        neuron: {type: random_spike, probability: 1.0, spike_amplitude: 1.0}
      hue_order:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "P_k = 1 iff mbar_k >= mbar_(k+1): neighbouring channel masses, leaky-averaged"
        # v <- 0.95 v + m_k - m_(k+1): v is (20x) the difference of the leaky averages of
        # the two masses (over ~20 ticks), its sign the comparison; a tie counts for k
        neuron: {type: integrate_fire, persistence: 0.95, threshold: 0.0}
        reset: episode
      landmark_present:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "1 while landmark mass lies within one channel of k (bridges 1-2 tick gaps)"
        # v <- 0.5 v + W_k >= 0.25: a pixel (W ~ 1) seen every tick leaves v ~ 2, which
        # stays above 0.25 for 2 ticks without it, so a distant landmark that covers a pixel
        # centre only now and then keeps its identity
        neuron: {type: integrate_fire, persistence: 0.5, threshold: 0.25}
        reset: episode
      landmark_settled:
        shape: [1, 24]
        doc: "1 once landmark_present has been on for 27 ticks in a row: identity may start"
        # v <- 0.95 v + 0.05 present >= 0.75, i.e. 1 - 0.95^n >= 0.75 after n = 27 ticks
        # (0.9 s), by which time hue_order averages ~20 hue samples (noise ~0.7 deg)
        neuron: {type: integrate_fire, persistence: 0.95, threshold: 0.75}
        reset: episode
      near_on:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "V_k >= 7.5, i.e. a landmark of >= 8 px (w(r_det) = 7.66): nearer than 0.287-0.328 m"
        neuron: {type: integrate_fire, threshold: 0.5}    # V_k - 7 >= 0.5
        reset: episode
      near_hold:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "V_k >= 6.5, i.e. a landmark of >= 7 px (w(0.35) = 6.56): nearer than 0.328-0.383 m"
        neuron: {type: integrate_fire, threshold: 0.5}    # V_k - 6 >= 0.5
        reset: episode
      hue_peak:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "L_k = 1 iff channel k is a local maximum of the averaged masses: P_k - P_(k-1) >= 0.5"
        neuron: {type: integrate_fire, threshold: 0.5}
        reset: episode
      identity:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "one winner per visible landmark: the hue channel of its (averaged) mass peak"
        neuron: {type: integrate_fire, threshold: 0.5}
        reset: episode
      landmark_size:
        shape: [1, 24]
        doc: "apparent size (pixels) of the landmark of each identity: W_k where identity_k"
        neuron: {type: linear_threshold}
        reset: episode
      encounter:
        shape: 1
        doc: "1 while the nearest landmark is within r_det (on >= 8 px, off <= 6 px)"
        neuron: {type: integrate_fire, threshold: 0.5}
        reset: episode
      encounter_id:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "identity of the current encounter: identity_k, encounter and near_hold near k"
        neuron: {type: integrate_fire, threshold: 0.5}
        reset: episode
      bearing_gate:
        shape: [1, 24]
        doc: "hue channels of the encountered landmark: within one channel of encounter_id"
        neuron: {type: integrate_fire, threshold: 0.5}
        reset: episode
      bearing_map:
        shape: [36, 24]
        doc: "cam_colour restricted to the channels of bearing_gate"
        neuron: {type: linear_threshold}
        reset: episode
      bearing:
        shape: [36, 1]
        topology: {type: rect, wrap_x: true}
        doc: "egocentric sector profile (pixels per 10-deg sector) of the encountered landmark"
        neuron: {type: linear_threshold}
        reset: episode

connections:
  # --- hue_order: P_k from the channel masses m_k and m_(k+1) of the camera ---------------
  # mapped 36x24 -> 1x24 puts the projection point of target row k at (18.5, k); the 36 x 1
  # receptive field around it is the whole row k, so each connection sums a row over the
  # 36 sectors. cam_colour does not wrap, so the rows that wrap are separate connections.
  - name: colour_order_own
    source: cam_colour
    target: hue_order
    pattern: {type: mapped}
    arborization: {type: rect, width: 36, height: 1}
  - name: colour_order_next           # row k + 1 -> P_k, k = 1..23 (1-based)
    source: cam_colour
    target: hue_order
    kind: inhibitory
    pattern: {type: mapped, source: {region: [1, 2, 36, 23]}, target: {region: [1, 1, 1, 23]}}
    arborization: {type: rect, width: 36, height: 1}
  - name: colour_order_next_wrap      # row 1 -> P_24
    source: cam_colour
    target: hue_order
    kind: inhibitory
    pattern: {type: mapped, source: {region: [1, 1, 36, 1]}, target: {region: [1, 24, 1, 1]}}
    arborization: {type: rect, width: 36, height: 1}

  # --- windows of the camera: W_k for presence and size, V_k for the encounter -----------
  # the 36 x 3 field around (18.5, k) is rows k-1..k+1 (clipped at the edges of cam_colour);
  # the _lo / _hi connections add the wrapped rows 24 -> W_1 and 1 -> W_24.
  - {name: colour_present, source: cam_colour, target: landmark_present, pattern: mapped,
     arborization: {type: rect, width: 36, height: 3}}
  - {name: colour_present_lo, source: cam_colour, target: landmark_present,
     pattern: {type: mapped, source: {region: [1, 24, 36, 1]}, target: {region: [1, 1, 1, 1]}},
     arborization: {type: rect, width: 36, height: 1}}
  - {name: colour_present_hi, source: cam_colour, target: landmark_present,
     pattern: {type: mapped, source: {region: [1, 1, 36, 1]}, target: {region: [1, 24, 1, 1]}},
     arborization: {type: rect, width: 36, height: 1}}
  - {name: colour_size, source: cam_colour, target: landmark_size, pattern: mapped,
     arborization: {type: rect, width: 36, height: 3}}
  - {name: colour_size_lo, source: cam_colour, target: landmark_size,
     pattern: {type: mapped, source: {region: [1, 24, 36, 1]}, target: {region: [1, 1, 1, 1]}},
     arborization: {type: rect, width: 36, height: 1}}
  - {name: colour_size_hi, source: cam_colour, target: landmark_size,
     pattern: {type: mapped, source: {region: [1, 1, 36, 1]}, target: {region: [1, 24, 1, 1]}},
     arborization: {type: rect, width: 36, height: 1}}
  # the pair windows V_k = m_k + m_(k+1) of the encounter: row k (36 x 1 field) and row k + 1
  # (source rows 2..24 -> targets 1..23, and the wrapped row 1 -> target 24)
  - {name: colour_near_on, source: cam_colour, target: near_on, pattern: mapped,
     arborization: {type: rect, width: 36, height: 1}}
  - {name: colour_near_on_next, source: cam_colour, target: near_on,
     pattern: {type: mapped, source: {region: [1, 2, 36, 23]}, target: {region: [1, 1, 1, 23]}},
     arborization: {type: rect, width: 36, height: 1}}
  - {name: colour_near_on_wrap, source: cam_colour, target: near_on,
     pattern: {type: mapped, source: {region: [1, 1, 36, 1]}, target: {region: [1, 24, 1, 1]}},
     arborization: {type: rect, width: 36, height: 1}}
  - {name: colour_near_hold, source: cam_colour, target: near_hold, pattern: mapped,
     arborization: {type: rect, width: 36, height: 1}}
  - {name: colour_near_hold_next, source: cam_colour, target: near_hold,
     pattern: {type: mapped, source: {region: [1, 2, 36, 23]}, target: {region: [1, 1, 1, 23]}},
     arborization: {type: rect, width: 36, height: 1}}
  - {name: colour_near_hold_wrap, source: cam_colour, target: near_hold,
     pattern: {type: mapped, source: {region: [1, 1, 36, 1]}, target: {region: [1, 24, 1, 1]}},
     arborization: {type: rect, width: 36, height: 1}}
  # the encounter thresholds as biases: V - 7 >= 0.5 and V - 6 >= 0.5
  - {name: bias_near_on, source: adaptive_bias, target: near_on, kind: inhibitory,
     synapse: {type: fixed, weight: 7.0}}
  - {name: bias_near_hold, source: adaptive_bias, target: near_hold, kind: inhibitory,
     synapse: {type: fixed, weight: 6.0}}

  # --- landmark_settled: 27 ticks of presence before a winner may start ------------------
  - {name: present_settles, source: landmark_present, target: landmark_settled,
     pattern: one_to_one, synapse: {type: fixed, weight: 0.05}}

  # --- hue_peak: L_k = P_k AND NOT P_(k-1) = [P_k - P_(k-1) >= 0.5] ----------------------
  # one comparator per pair of neighbours, so exactly one of two equal channels is the peak
  - {name: order_to_peak, source: hue_order, target: hue_peak, pattern: one_to_one}
  - {name: order_prev_to_peak, source: hue_order, target: hue_peak, kind: inhibitory,
     pattern: {type: mapped, source: {region: [1, 1, 1, 23]}, target: {region: [1, 2, 1, 23]}}}
  - {name: order_prev_to_peak_wrap, source: hue_order, target: hue_peak, kind: inhibitory,
     pattern: {type: mapped, source: {region: [1, 24, 1, 1]}, target: {region: [1, 1, 1, 1]}}}

  # --- identity: a peak that starts once settled, holds, and blocks its neighbours -------
  #   u_k = 8 L_k + 2 (L_(k-1) + L_(k+1)) + 5 I_k + 4 settled_k - 10 (I_(k-1) + I_(k+1)),
  # and I_k = 1 iff u_k >= 10 while present_k (v = u_k + 20 present_k - 29.5 >= 0.5). Cases
  # (two peaks are never neighbours):
  #   start:     own peak, settled                         8 + 4 = 12
  #   too early: own peak, not settled                     8                     -> off
  #   no:        peak(s) next door, not winning            2 + 4 = 6 (8 with two) -> off
  #   hold:      winning, own peak                         8 + 5 + 4 = 17
  #   hold:      winning, the peak moved next door         2 + 5 + 4 = 11        (hue noise)
  #   release:   winning, no peak within one channel       5 + 4 = 9             -> off
  #   blocked:   own peak next to a winner                 12 - 10 = 2           -> off
  #   no landmark mass near k (present_k = 0)              <= 19 - 29.5          -> off
  - {name: peak_to_identity, source: hue_peak, target: identity, pattern: one_to_one,
     synapse: {type: fixed, weight: 8.0}}
  - name: peak_next_door                # the two neighbours on the hue ring, not the cell
    source: hue_peak
    target: identity
    synapse: {type: fixed, weight: 2.0}
    pattern: one_to_one
    arborization: {type: rect_window, inner_width: 1, inner_height: 1, outer_width: 1,
                   outer_height: 3}
  - {name: identity_hold, source: identity, target: identity, pattern: one_to_one,
     synapse: {type: fixed, weight: 5.0}}
  - name: identity_blocks_neighbours
    source: identity
    target: identity
    kind: inhibitory
    synapse: {type: fixed, weight: 10.0}
    pattern: one_to_one
    arborization: {type: rect_window, inner_width: 1, inner_height: 1, outer_width: 1,
                   outer_height: 3}
  - {name: settled_to_identity, source: landmark_settled, target: identity,
     pattern: one_to_one, synapse: {type: fixed, weight: 4.0}}
  - {name: present_to_identity, source: landmark_present, target: identity,
     pattern: one_to_one, synapse: {type: fixed, weight: 20.0}}
  - {name: bias_identity, source: adaptive_bias, target: identity, kind: inhibitory,
     synapse: {type: fixed, weight: 29.5}}

  # --- landmark_size: W_k gated by identity_k: W_k + 200 identity_k - 200, rectified -----
  # (200 exceeds any window, the camera has 180 pixels: a cell without identity stays 0)
  - {name: identity_gates_size, source: identity, target: landmark_size, pattern: one_to_one,
     synapse: {type: fixed, weight: 200.0}}
  - {name: bias_size, source: adaptive_bias, target: landmark_size, kind: inhibitory,
     synapse: {type: fixed, weight: 200.0}}

  # --- encounter: on if any pair is at the on size, held while any is at the hold size ---
  # v = 30 n_on + n_hold + 25 (encounter - 1) >= 0.5, with n_on <= n_hold <= 24 the numbers
  # of pairs whose mass reaches 7.5 / 6.5. Off: n_hold - 25 < 0.5 unless a pair is at the
  # on size (then >= 30 - 25 = 5). On: 25 - 25 + n_hold >= 0.5 iff n_hold >= 1.
  # The "any" takes the maximum over landmarks: one landmark of 8 px starts an encounter,
  # several small ones never do.
  - {name: on_to_encounter, source: near_on, target: encounter,
     synapse: {type: fixed, weight: 30.0}}
  - {name: hold_to_encounter, source: near_hold, target: encounter}
  - {name: encounter_hold, source: encounter, target: encounter,
     synapse: {type: fixed, weight: 25.0}}
  - {name: bias_encounter, source: adaptive_bias, target: encounter, kind: inhibitory,
     synapse: {type: fixed, weight: 25.0}}

  # --- encounter_id: 4 identity_k + 4 encounter + near_hold_(k-1) + near_hold_k - 8 >= 0.5 -
  # needs all three: the winner of a landmark at the hold size (pair (k-1, k) or (k, k+1))
  # during an encounter. near_hold arrives one tick late to meet the encounter of its image.
  - {name: identity_to_encounter_id, source: identity, target: encounter_id,
     pattern: one_to_one, synapse: {type: fixed, weight: 4.0}}
  - {name: encounter_to_encounter_id, source: encounter, target: encounter_id,
     synapse: {type: fixed, weight: 4.0}}
  - {name: hold_to_encounter_id, source: near_hold, target: encounter_id, pattern: one_to_one,
     delay: {type: uniform, value: 1}}
  - {name: hold_prev_to_encounter_id, source: near_hold, target: encounter_id,
     pattern: {type: mapped, source: {region: [1, 1, 1, 23]}, target: {region: [1, 2, 1, 23]}},
     delay: {type: uniform, value: 1}}
  - {name: hold_prev_to_encounter_id_wrap, source: near_hold, target: encounter_id,
     pattern: {type: mapped, source: {region: [1, 24, 1, 1]}, target: {region: [1, 1, 1, 1]}},
     delay: {type: uniform, value: 1}}
  - {name: bias_encounter_id, source: adaptive_bias, target: encounter_id, kind: inhibitory,
     synapse: {type: fixed, weight: 8.0}}

  # --- bearing: the camera's sector profile over the encountered landmark's channels -----
  # gate_j = [encounter_id within one channel of j]; map(s, j) = cam(s, j) + 200 gate_j - 200,
  # rectified; bearing_s = sum_j map(s, j)
  - {name: encounter_id_to_gate, source: encounter_id, target: bearing_gate,
     pattern: one_to_one, arborization: {type: rect, width: 1, height: 3}}
  - {name: colour_to_bearing_map, source: cam_colour, target: bearing_map, pattern: one_to_one}
  - name: gate_to_bearing_map          # mapped 1x24 -> 36x24, mode all: gate j -> row j
    source: bearing_gate
    target: bearing_map
    synapse: {type: fixed, weight: 200.0}
    pattern: {type: mapped, mode: all}
  - {name: bias_bearing_map, source: adaptive_bias, target: bearing_map, kind: inhibitory,
     synapse: {type: fixed, weight: 200.0}}
  - name: bearing_map_to_bearing       # column sums: the 1 x 24 field around (s, 12.5)
    source: bearing_map
    target: bearing
    pattern: mapped
    arborization: {type: rect, width: 1, height: 24}
