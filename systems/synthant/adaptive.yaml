# Adaptive layer of the SyntheticAnt (spec §1.4, §1.1, §10 F0): landmark identity, apparent
# size (range), bearing and the encounter event, from the arena's colour camera. Built-in
# neuron types only.
#
# Input: cam_colour (world.yaml), 36 x 24 = [sector x, hue channel y]: cell (s, k) is the sum
# over the landmark pixels p of sector s of c_k(h_p), a von Mises hue tuning (kappa 50)
# normalised over k. So one landmark pixel adds exactly 1, a landmark of N pixels adds N to
# the map, and its mass sits in the 2-3 channels nearest its hue: >= 96.7 % in the nearest
# two and >= 98.3 % in the best three adjacent ones, whatever the hue (channels are 15 deg of
# hue, landmark hues 36 deg apart in arena A). Hue noise (3 deg per landmark per tick) is
# already in the camera. Notation below: m_k = sum_s cam(s, k), the mass of channel k, and
# W_k = m_(k-1) + m_k + m_(k+1), a three-channel window (channels wrap: 23 | 0).
#
# Outputs (names used by the rest of the model; every channel group is [1, 24], flat index =
# hue channel k, centred at k * 15 deg of hue):
#   identity       1 on the winning hue channel of each visible landmark, 0 elsewhere
#   landmark_size  W_k at the winners: the landmark's size in pixels (2 deg each), i.e. the
#                  range code rho = R / sin(size * 1 deg), R = 0.04 m
#   encounter      1 while the nearest landmark is within r_det = 0.30 m, with hysteresis
#   encounter_id   1 on the identity (identities) of the landmark(s) of the current encounter
#   bearing        [36, 1] sectors: the pixels of the encountered landmark per 10-deg sector
#                  (sector 0 just clockwise of straight back, counter-clockwise on, 17 | 18
#                  straddle ahead), 0 when there is no encounter
#
# Latency (ticks after the camera group; the camera group itself is one tick after the pose):
# hue_order, landmark_present, near_* +1, identity and encounter +2, landmark_size +1 for the
# window (gated by identity), encounter_id +3, bearing +6.
#
# Encounter geometry. A landmark of radius R = 0.04 m at centre distance d covers
# w(d) = 2 asin(R / d) / 2 deg pixel widths, and a pixel counts if its centre ray hits, so the
# pixel count is floor(w) or ceil(w) depending on where the pixel grid falls:
#   w(r_det = 0.30) = 7.66 px  ->  on at >= 8 px:  d in (R/sin 8 deg, R/sin 7 deg] = (0.287, 0.328]
#   w(0.35)         = 6.56 px  ->  off at <= 6 px: d in (R/sin 7 deg, R/sin 6 deg] = (0.328, 0.383]
# i.e. thresholds 7.66 (on) and 6.56 (hold) on the window mass, which the best window of a
# landmark reaches within 1.7 %: 8 px give >= 7.87 > 7.66, 7 px lie in [6.88, 7.0] (hold, no
# new onset), 6 px give <= 6.0 < 6.56. Since the count at one distance varies by one pixel
# at most, a count of 8 can never follow a count of 6 while the robot moves away: one pass
# is one on-period, hue noise or not (only the best window counts, and every hue has one).
#
# Identity. Channel k wins when its (leaky-averaged) mass is a local maximum over the hue
# ring, with ties broken by one comparator per pair of neighbours (P_k = [m_k >= m_(k+1)]:
# k is a local maximum iff P_k = 1 and P_(k-1) = 0), so a landmark whose mass splits evenly
# over two channels still gets exactly one winner, and landmarks whose hues are >= 3 channels
# (45 deg) apart keep one winner each. The winner then holds while the local maximum stays
# within one channel of it (hue noise moves it by one channel at most), and blocks its two
# neighbours; it lets go when the landmark is gone. Averaging the comparator input over
# ~10 ticks (persistence 0.9) cuts the hue noise seen by the competition from 3 deg to about
# 0.7 deg, so the winner is the channel nearest the landmark's true hue unless that hue lies
# within ~1 deg of a channel boundary; then either neighbour may win on a pass, and holds.
#
# Limits: two landmarks 1-2 channels apart in hue share a winner; two landmarks at the hold
# size or nearer during one encounter are both marked in encounter_id; landmark_size is the
# window at the winner, exact to 1.7 % while the hue is within half a channel of the winner
# (hue noise can lower it by up to ~10 % for a tick when the winner is held off-centre).
processes:
  adaptive:
    groups:
      adaptive_bias:
        shape: 1
        doc: "constant 1: the bias of the gates (a gate adds 200 x and the bias takes 200 off)"
        neuron: {type: random_spike, probability: 1.0, spike_amplitude: 1.0}
      hue_order:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "P_k = 1 iff mbar_k >= mbar_(k+1): neighbouring channel masses, leaky-averaged"
        # v <- 0.9 v + m_k - m_(k+1): v is (10x) the difference of the leaky averages of
        # the two masses, its sign the comparison; threshold 0 makes a tie count for k
        neuron: {type: integrate_fire, persistence: 0.9, threshold: 0.0}
        reset: episode
      landmark_present:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "1 while landmark mass lies within one channel of k (bridges 2-tick gaps)"
        # v <- 0.5 v + W_k >= 0.25: one pixel (W >= 0.98) keeps it on for 2 more ticks, so a
        # distant landmark that covers a pixel centre only every other tick keeps its identity
        neuron: {type: integrate_fire, persistence: 0.5, threshold: 0.25}
        reset: episode
      near_on:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "W_k >= 7.66 = w(r_det): a landmark of >= 8 px, nearer than 0.287-0.328 m"
        neuron: {type: integrate_fire, threshold: 7.66}
      near_hold:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "W_k >= 6.56 = w(r_det + 0.05): a landmark of >= 7 px, nearer than 0.328-0.383 m"
        neuron: {type: integrate_fire, threshold: 6.56}
      identity:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "one winner per visible landmark: the hue channel of its (averaged) mass peak"
        neuron: {type: integrate_fire, threshold: 0.9}
        reset: episode
      landmark_size:
        shape: [1, 24]
        doc: "apparent size (pixels) of the landmark of each identity: W_k where identity_k"
        neuron: {type: linear_threshold}
      encounter:
        shape: 1
        doc: "1 while the nearest landmark is within r_det (on >= 8 px, off <= 6 px)"
        neuron: {type: integrate_fire, threshold: 0.5}
        reset: episode
      encounter_id:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "identity of the current encounter: identity_k, encounter and near_hold near k"
        neuron: {type: integrate_fire, threshold: 8.5}
        reset: episode
      bearing_gate:
        shape: [1, 24]
        doc: "hue channels of the encountered landmark: within one channel of encounter_id"
        neuron: {type: integrate_fire, threshold: 0.5}
      bearing_map:
        shape: [36, 24]
        doc: "cam_colour restricted to the channels of bearing_gate"
        neuron: {type: linear_threshold}
      bearing:
        shape: [36, 1]
        topology: {type: rect, wrap_x: true}
        doc: "egocentric sector profile (pixels per 10-deg sector) of the encountered landmark"
        neuron: {type: linear_threshold}

connections:
  # --- hue_order: P_k from the channel masses m_k and m_(k+1) of the camera ----------------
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

  # --- three-channel windows W_k of the camera, for presence, encounter and size ----------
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
  - {name: colour_near_on, source: cam_colour, target: near_on, pattern: mapped,
     arborization: {type: rect, width: 36, height: 3}}
  - {name: colour_near_on_lo, source: cam_colour, target: near_on,
     pattern: {type: mapped, source: {region: [1, 24, 36, 1]}, target: {region: [1, 1, 1, 1]}},
     arborization: {type: rect, width: 36, height: 1}}
  - {name: colour_near_on_hi, source: cam_colour, target: near_on,
     pattern: {type: mapped, source: {region: [1, 1, 36, 1]}, target: {region: [1, 24, 1, 1]}},
     arborization: {type: rect, width: 36, height: 1}}
  - {name: colour_near_hold, source: cam_colour, target: near_hold, pattern: mapped,
     arborization: {type: rect, width: 36, height: 3}}
  - {name: colour_near_hold_lo, source: cam_colour, target: near_hold,
     pattern: {type: mapped, source: {region: [1, 24, 36, 1]}, target: {region: [1, 1, 1, 1]}},
     arborization: {type: rect, width: 36, height: 1}}
  - {name: colour_near_hold_hi, source: cam_colour, target: near_hold,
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

  # --- identity: local maximum of the averaged masses, with hold and neighbour blocking ---
  # v_k = (P_k - P_(k-1)) + 0.4 (P_(k+1) - P_(k-2)) + 0.6 I_k - (I_(k-1) + I_(k+1))
  #       + 5 present_k - 5,                                        on iff v_k >= 0.9.
  # x_j = P_j - P_(j-1) is +1 at a local maximum, -1 at a minimum, 0 elsewhere, and the
  # second term is 0.4 (x_(k-1) + x_k + x_(k+1)): so own maximum 1.4 (on), maximum next door
  # 0.4 (off) or 0.6 + 0.4 = 1.0 when k already wins (hold), k winning with no maximum within
  # one channel 0.6 (off: the landmark went), own maximum next to a winner 1.4 - 1 = 0.4
  # (blocked). No landmark mass near k (present_k = 0) takes 5 off: always off.
  - {name: order_own, source: hue_order, target: identity, pattern: one_to_one}
  - {name: order_next, source: hue_order, target: identity, synapse: {type: fixed, weight: 0.4},
     pattern: {type: mapped, source: {region: [1, 2, 1, 23]}, target: {region: [1, 1, 1, 23]}}}
  - {name: order_next_wrap, source: hue_order, target: identity,
     synapse: {type: fixed, weight: 0.4},
     pattern: {type: mapped, source: {region: [1, 1, 1, 1]}, target: {region: [1, 24, 1, 1]}}}
  - {name: order_prev, source: hue_order, target: identity, kind: inhibitory,
     pattern: {type: mapped, source: {region: [1, 1, 1, 23]}, target: {region: [1, 2, 1, 23]}}}
  - {name: order_prev_wrap, source: hue_order, target: identity, kind: inhibitory,
     pattern: {type: mapped, source: {region: [1, 24, 1, 1]}, target: {region: [1, 1, 1, 1]}}}
  - {name: order_prev2, source: hue_order, target: identity, kind: inhibitory,
     synapse: {type: fixed, weight: 0.4},
     pattern: {type: mapped, source: {region: [1, 1, 1, 22]}, target: {region: [1, 3, 1, 22]}}}
  - {name: order_prev2_wrap, source: hue_order, target: identity, kind: inhibitory,
     synapse: {type: fixed, weight: 0.4},
     pattern: {type: mapped, source: {region: [1, 23, 1, 2]}, target: {region: [1, 1, 1, 2]}}}
  - {name: identity_hold, source: identity, target: identity, pattern: one_to_one,
     synapse: {type: fixed, weight: 0.6}}
  - name: identity_blocks_neighbours   # the two neighbours on the hue ring, not the cell itself
    source: identity
    target: identity
    kind: inhibitory
    pattern: one_to_one
    arborization: {type: rect_window, inner_width: 1, inner_height: 1, outer_width: 1,
                   outer_height: 3}
  - {name: present_to_identity, source: landmark_present, target: identity,
     pattern: one_to_one, synapse: {type: fixed, weight: 5.0}}
  - {name: bias_identity, source: adaptive_bias, target: identity, kind: inhibitory,
     synapse: {type: fixed, weight: 5.0}}

  # --- landmark_size: W_k gated by identity_k: W_k + 200 identity_k - 200 >= 0 ------------
  # (200 exceeds any window: 180 pixels in all, so a cell without identity stays at 0)
  - {name: identity_gates_size, source: identity, target: landmark_size, pattern: one_to_one,
     synapse: {type: fixed, weight: 200.0}}
  - {name: bias_size, source: adaptive_bias, target: landmark_size, kind: inhibitory,
     synapse: {type: fixed, weight: 200.0}}

  # --- encounter: on if any window is at the on size, held while any is at the hold size --
  # v = 30 n_on + n_hold + 25 (encounter - 1) >= 0.5, with n_on, n_hold <= 24 the numbers of
  # channels whose window reaches 7.66 / 6.56 (n_hold >= n_on). Off: n_hold - 25 < 0.5 unless
  # a window is at the on size (>= 30 - 25 = 5). On: 25 - 25 + n_hold >= 0.5 iff n_hold >= 1.
  # The maximum over landmarks is taken by the "any": one landmark at 8 px starts an
  # encounter, several small ones never do.
  - {name: on_to_encounter, source: near_on, target: encounter,
     synapse: {type: fixed, weight: 30.0}}
  - {name: hold_to_encounter, source: near_hold, target: encounter}
  - {name: encounter_hold, source: encounter, target: encounter,
     synapse: {type: fixed, weight: 25.0}}
  - {name: bias_encounter, source: adaptive_bias, target: encounter, kind: inhibitory,
     synapse: {type: fixed, weight: 25.0}}

  # --- encounter_id: 4 identity_k + 4 encounter + sum_(j = k-1..k+1) near_hold_j >= 8.5 ---
  # needs all three: the winner of a landmark that is at the hold size during an encounter.
  # near_hold arrives with one tick of delay, so all three inputs stem from the same image.
  - {name: identity_to_encounter_id, source: identity, target: encounter_id,
     pattern: one_to_one, synapse: {type: fixed, weight: 4.0}}
  - {name: encounter_to_encounter_id, source: encounter, target: encounter_id,
     synapse: {type: fixed, weight: 4.0}}
  - {name: hold_to_encounter_id, source: near_hold, target: encounter_id, pattern: one_to_one,
     arborization: {type: rect, width: 1, height: 3}, delay: {type: uniform, value: 1}}

  # --- bearing: the camera's sector profile over the encountered landmark's channels ------
  - {name: encounter_id_to_gate, source: encounter_id, target: bearing_gate,
     pattern: one_to_one, arborization: {type: rect, width: 1, height: 3}}
  - {name: colour_to_bearing_map, source: cam_colour, target: bearing_map, pattern: one_to_one}
  - name: gate_to_bearing_map          # channel j of the gate -> row j of the map (all sectors)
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
