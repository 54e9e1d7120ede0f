# Adaptive layer of the SyntheticAnt (docs/model.md §1.4, §1.1, §5): landmark identity, apparent size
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
# Notation: m_k = sum_s cam(s, k), the mass of channel k; W_k = m_(k-1) + m_k + m_(k+1), a
# three-channel window (>= 99.9 % of a landmark's pixels at its winner); channels wrap (23 | 0).
#
# Outputs (names used by the rest of the model; channel groups are [1, 24], flat index =
# hue channel k, centred at k * 15 deg of hue):
#   identity           1 on the winning hue channel of each visible landmark, 0 elsewhere
#   landmark_size      W_k where identity_k: that landmark's size in pixels (2 deg each), the
#                      range code: rho = R / sin(size * 1 deg), R = 0.04 m
#   encounter_channel  1 on the channel of each landmark within r_det = 0.30 m (hysteresis,
#                      winner-take-all: one pass, one on-period, on one channel)
#   encounter          1 while any landmark is encountered
#   encounter_start    1 on the first tick of each encounter_channel on-period
#   encounter_id       encounter_channel 3 ticks later: the identity of each encounter, on
#                      the tick its latches hold the onset image
#   encounter_size     latch: W_k of the onset image while encounter_id_k, else 0
#   encounter_bearing  [36, 24] latch: the onset image's row k (sector profile of the
#                      landmark, egocentric: sector 0 just clockwise of straight back,
#                      counter-clockwise on, 17 | 18 straddle ahead, 27 is 90 deg left)
#
# Latency, in ticks after the camera group that shows an image (of the pose of the tick
# before): near_on / near_hold 1, encounter_channel 2, encounter and encounter_start 3,
# encounter_id with encounter_size and encounter_bearing 5, identity 3. A landmark that
# comes into view gets its identity after 27 ticks (0.9 s, see landmark_settled) and keeps
# it while it stays in view.
#
# Encounter geometry. A landmark of radius R = 0.04 m at centre distance d spans
# w(d) = 2 asin(R / d) / 2 deg pixel widths, and a pixel counts if its centre ray hits, so the
# count is floor(w) or ceil(w), depending on where the pixel grid falls:
#   w(r_det = 0.30) = 7.66 px -> on at >= 8 px: d in (R/sin 8 deg, R/sin 7 deg] = (0.287, 0.328]
#   off at <= 5 px: d in (R/sin 6 deg, R/sin 5 deg] = (0.383, 0.459], beyond r_det + 0.05
# Counts are integers: thresholds 7.5 (on) and 5.5 (hold) on W_k, halfway between counts.
# The hold ends only beyond r_det + 0.05 m (docs/model.md §1.1): with a hold at 7 px (off at 6 px, d
# possibly 0.328 m) a robot lingering near r_det started the same landmark again and again.
# The onset needs the on size on two images in a row, so that one image in which hue noise
# (2 sigma, per landmark and tick) pushes a third of a near neighbour's mass into the window
# starts nothing. A landmark met while another is still held is its own encounter (its own
# channel, size and bearing), unless the two are <= 2 channels apart in hue.
#
# The latch. encounter_start gates the camera into size_sample / bearing_sample for one tick
# (through connection delays, the image the onset was decided on), and the latches
# (persistence 1, clipped at 0) keep the sample while the channel is on and empty when it
# ends. encounter_id is encounter_channel delayed to the latches' tick, so the contextual
# layer reads identity, size and bearing of one image on the encounter's first tick.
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
# Limits: landmarks < 2 channels (30 deg) apart in hue share a winner; two landmarks <= 2
# channels apart in hue (arena A's neighbours in hue are 2 or 3 apart) are not encountered at
# the same time: the second starts when the first has ended and 13 ticks passed;
# landmark_size and encounter_size are W at the winner, >= 99.9 % of the pixel count, plus
# what a neighbour in hue leaks into the window: 3 % of its size at 2 channels, up to a third
# for a tick when hue noise (2 sigma) pushes it half a channel closer.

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
        doc: "W_k >= 7.5, i.e. a landmark of >= 8 px (w(r_det) = 7.66): nearer than 0.287-0.328 m"
        neuron: {type: integrate_fire, threshold: 0.5}    # W_k - 7 >= 0.5
        reset: episode
      near_hold:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "W_k >= 5.5, i.e. a landmark of >= 6 px: nearer than 0.383-0.459 m (> r_det + 0.05)"
        neuron: {type: integrate_fire, threshold: 0.5}    # W_k - 5 >= 0.5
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
      encounter_channel:
        shape: [1, 24]
        topology: {type: rect, wrap_y: true}
        doc: "the hue channel of each landmark within r_det: starts on a winner, holds, blocks +-2"
        neuron: {type: integrate_fire, threshold: 0.5}
        reset: episode
      encounter_refractory:
        shape: [1, 24]
        doc: "1 during and 13 ticks after an encounter on channel k: no restart near k"
        # v <- min(1, 0.95 v + E_k) >= 0.5: 1 while on, then 0.95^n >= 0.5 for n <= 13
        neuron: {type: integrate_fire, persistence: 0.95, clip: true, vm_min: 0.0, vm_max: 1.0,
                 threshold: 0.5}
        reset: episode
      encounter:
        shape: 1
        doc: "1 while any landmark is encountered (any encounter_channel)"
        neuron: {type: integrate_fire, threshold: 0.5}
        reset: episode
      encounter_start:
        shape: [1, 24]
        doc: "1 on the first tick of an encounter_channel on-period"
        neuron: {type: integrate_fire, threshold: 0.5}
        reset: episode
      encounter_id:
        shape: [1, 24]
        doc: "identity of each current encounter: encounter_channel, 3 ticks on, with its latches"
        neuron: {type: integrate_fire, threshold: 0.5}
        reset: episode
      size_sample:
        shape: [1, 24]
        doc: "W_k of the onset image on the start tick of channel k, else 0"
        neuron: {type: linear_threshold}
        reset: episode
      encounter_size:
        shape: [1, 24]
        doc: "latch: the apparent size (pixels) at onset of the landmark met on channel k"
        # v <- v + sample + 1000 encounter - 1000, clipped to [0, 1000]: takes the sample on
        # the onset tick (v = 0 before), holds it, and empties when the encounter ends
        neuron: {type: linear_threshold, persistence: 1.0, clip: true, vm_min: 0.0,
                 vm_max: 1000.0}
        reset: episode
      bearing_sample:
        shape: [36, 24]
        doc: "cam_colour (sector s, channel k) of the onset image on the start tick of k, else 0"
        neuron: {type: linear_threshold}
        reset: episode
      encounter_bearing:
        shape: [36, 24]
        doc: "latch: the sector profile at onset of the landmark met on channel k (column k)"
        neuron: {type: linear_threshold, persistence: 1.0, clip: true, vm_min: 0.0,
                 vm_max: 1000.0}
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
  # the three-channel windows W_k of the onset and the hold (as colour_present)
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
  # the thresholds as biases: W - 7 >= 0.5 and W - 5 >= 0.5
  - {name: bias_near_on, source: adaptive_bias, target: near_on, kind: inhibitory,
     synapse: {type: fixed, weight: 7.0}}
  - {name: bias_near_hold, source: adaptive_bias, target: near_hold, kind: inhibitory,
     synapse: {type: fixed, weight: 5.0}}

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

  # --- encounter_channel: hysteresis and a winner-take-all over the hue channels ---------
  #   v_k = 100 hold_k + 4 I_k + 2 on_k(t) + 2 on_k(t - 1) + 70 E_k
  #         - 6 sum_(|j - k| <= 2) R_j - 6 sum_(0 < |j - k| <= 2) E_j - 107.5 >= 0.5
  # with hold_k = near_hold_k (W_k >= 6.5), on_k = near_on_k (W_k >= 7.5) on this image and
  # the one before, I_k the identity, R the refractory cells and E the cells
  # themselves. Cases:
  #   start:    hold, winner, on size on two images, nothing within 2 channels      108
  #   no:       the on size on one image only (hue noise, or one lucky pixel)       106
  #   no:       hold and the on size without the winner (a neighbour in hue)        104
  #   blocked:  a start within 2 channels of an encounter, or 13 ticks after one    102
  #   hold:     on, at the hold size, whatever the identity and the neighbours      >= 116
  #   release:  below the hold size (<= 6 px)                                       <= 78
  # A held cell ignores the identity and the neighbours, so one pass is one on-period on one
  # channel: the identity's wobble to a neighbouring channel, or a neighbour in hue of a near
  # landmark (hue noise of 2 sigma pushes a third of its mass one channel over, for one
  # image), cannot start a second encounter while it lasts; nor, for 13 ticks (6.5 cm of
  # travel; leaving r_det + 0.05 m and coming back takes >= 20), can a landmark that drops
  # below the hold size for a few ticks behind another one. Landmarks >= 3 channels apart in
  # hue are met independently.
  - {name: hold_to_channel, source: near_hold, target: encounter_channel, pattern: one_to_one,
     synapse: {type: fixed, weight: 100.0}}
  - {name: identity_to_channel, source: identity, target: encounter_channel,
     pattern: one_to_one, synapse: {type: fixed, weight: 4.0}}
  - {name: on_to_channel, source: near_on, target: encounter_channel, pattern: one_to_one,
     synapse: {type: fixed, weight: 2.0}}
  - {name: on_before_to_channel, source: near_on, target: encounter_channel,
     pattern: one_to_one, synapse: {type: fixed, weight: 2.0}, delay: {type: uniform, value: 1}}
  - {name: refractory_blocks, source: encounter_refractory, target: encounter_channel,
     kind: inhibitory, pattern: one_to_one, synapse: {type: fixed, weight: 6.0},
     arborization: {type: rect, width: 1, height: 5}}
  - {name: channel_to_refractory, source: encounter_channel, target: encounter_refractory,
     pattern: one_to_one}
  - {name: channel_hold, source: encounter_channel, target: encounter_channel,
     pattern: one_to_one, synapse: {type: fixed, weight: 70.0}}
  - name: channel_blocks_neighbours     # the channels within two of an encounter
    source: encounter_channel
    target: encounter_channel
    kind: inhibitory
    synapse: {type: fixed, weight: 6.0}
    pattern: one_to_one
    arborization: {type: rect_window, inner_width: 1, inner_height: 1, outer_width: 1,
                   outer_height: 5}
  - {name: bias_channel, source: adaptive_bias, target: encounter_channel, kind: inhibitory,
     synapse: {type: fixed, weight: 107.5}}

  # --- encounter (any channel) and encounter_start (E_k(t) - E_k(t - 1) >= 0.5) ----------
  - {name: channel_to_encounter, source: encounter_channel, target: encounter}
  - {name: channel_to_start, source: encounter_channel, target: encounter_start,
     pattern: one_to_one}
  - {name: channel_was_on, source: encounter_channel, target: encounter_start, kind: inhibitory,
     pattern: one_to_one, delay: {type: uniform, value: 1}}

  # --- the latch: identity, size and bearing of the onset image, all on one tick ---------
  # Ticks after the camera group shows image c: near_* c + 1, encounter_channel c + 2,
  # encounter_start c + 3, the samples c + 4 (the camera through a delay of 3: image c), the
  # latches and encounter_id c + 5 (encounter_channel through a delay of 2). So encounter_id
  # rises on the same tick as encounter_size and encounter_bearing take the onset image, and
  # all three end together, 3 ticks after encounter_channel.
  - {name: channel_to_id, source: encounter_channel, target: encounter_id, pattern: one_to_one,
     delay: {type: uniform, value: 2}}
  # size_sample = (W_k + 200 start_k - 200)+ (200 exceeds any window: 180 pixels)
  - {name: colour_size_sample, source: cam_colour, target: size_sample, pattern: mapped,
     arborization: {type: rect, width: 36, height: 3}, delay: {type: uniform, value: 3}}
  - {name: colour_size_sample_lo, source: cam_colour, target: size_sample,
     pattern: {type: mapped, source: {region: [1, 24, 36, 1]}, target: {region: [1, 1, 1, 1]}},
     arborization: {type: rect, width: 36, height: 1}, delay: {type: uniform, value: 3}}
  - {name: colour_size_sample_hi, source: cam_colour, target: size_sample,
     pattern: {type: mapped, source: {region: [1, 1, 36, 1]}, target: {region: [1, 24, 1, 1]}},
     arborization: {type: rect, width: 36, height: 1}, delay: {type: uniform, value: 3}}
  - {name: start_gates_size, source: encounter_start, target: size_sample, pattern: one_to_one,
     synapse: {type: fixed, weight: 200.0}}
  - {name: bias_size_sample, source: adaptive_bias, target: size_sample, kind: inhibitory,
     synapse: {type: fixed, weight: 200.0}}
  # bearing_sample(s, k) = (cam(s, k) + 200 start_k - 200)+: row k alone, because a landmark's
  # hue noise is per landmark, so every channel's row is the same sector profile scaled by
  # c_k(h); rows k +- 1 would add 3 % of a neighbour in hue
  - {name: colour_bearing_sample, source: cam_colour, target: bearing_sample,
     pattern: one_to_one, delay: {type: uniform, value: 3}}
  - name: start_gates_bearing           # mapped 1x24 -> 36x24, mode all: start_k -> row k
    source: encounter_start
    target: bearing_sample
    synapse: {type: fixed, weight: 200.0}
    pattern: {type: mapped, mode: all}
  - {name: bias_bearing_sample, source: adaptive_bias, target: bearing_sample, kind: inhibitory,
     synapse: {type: fixed, weight: 200.0}}
  # latch = sample + 1000 E_k (delay 2, as encounter_id) - 1000, clipped at 0
  - {name: size_sample_to_latch, source: size_sample, target: encounter_size,
     pattern: one_to_one}
  - {name: channel_holds_size, source: encounter_channel, target: encounter_size,
     pattern: one_to_one, synapse: {type: fixed, weight: 1000.0},
     delay: {type: uniform, value: 2}}
  - {name: bias_size_latch, source: adaptive_bias, target: encounter_size, kind: inhibitory,
     synapse: {type: fixed, weight: 1000.0}}
  - {name: bearing_sample_to_latch, source: bearing_sample, target: encounter_bearing,
     pattern: one_to_one}
  - name: channel_holds_bearing
    source: encounter_channel
    target: encounter_bearing
    synapse: {type: fixed, weight: 1000.0}
    pattern: {type: mapped, mode: all}
    delay: {type: uniform, value: 2}
  - {name: bias_bearing_latch, source: adaptive_bias, target: encounter_bearing,
     kind: inhibitory, synapse: {type: fixed, weight: 1000.0}}
