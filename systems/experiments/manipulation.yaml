# Experiment (c), the manipulation / restoration task (docs/model.md §4.3, Figs. 8-9; corrections §10).
#
# The full SyntheticAnt (body, reactive, adaptive, PI) plus the contextual layer, in arena C
# (3 x 1.2 m corridor, nest right (2.8, 0.6), feeder left (0.2, 0.6), three wall-attached
# 0.2 x 0.45 m blocks that do not cut the straight route, the middle pair M1, M2 0.18 m off
# the line, N1..N3 near the nest and F1..F3 near the feeder drawn from the run seed; §10.2).
# 25 runs nest -> feeder: runs 1-21 unmanipulated (run 1 explores with an empty memory and
# gets 3000 s, §10.1; later runs 300 s), run 22 without the middle pair, runs 23-25 with the
# pair restored at its exact original positions.
#
#   neurosim run systems/experiments/manipulation.yaml --seed 3 -o /tmp/c_3.h5
#   neurosim plot /tmp/c_3.h5 --kind trajectory --episodes 20:25
#
# Metrics and criteria c1-c7 (TRT, normalised TRT, T_ROI, search anchors, straightness):
# models/synthant/paper/manipulation/. Reported figures need >= 40 seeds (§10.3).
neurosim: 1
name: manipulation
dt: 0.0333333333333
seed: 1
include:
  - ../synthant.yaml         # the whole ant; this file adds the protocol
episodes:
  count: 25
  first_timeout: 90000      # run 1: 3000 s (§10.1)
  timeout: 9000             # runs 2..25: 300 s (§1.1)
processes:
  arena:
    module:
      params:
        arena: {kind: C}
        manipulations:
          - {run: 22, remove: [M1, M2]}     # the manipulation
          - {run: 23, restore: [M1, M2]}    # back at their layout positions for 23..25
  contextual:
    module:
      params:
        # the arena's default hues ((j + 1/2) 45 deg snapped to the 15 deg hue channels):
        # names for the recorded columns and the events
        landmarks: {N1: 30, N2: 75, N3: 120, M1: 165, M2: 210, F1: 255, F2: 300, F3: 345}
record:
  every: 1
  # per tick only what the metrics need: the pose (arena), the contextual mode / confidence /
  # position (module recordables) and the 1-cell behaviour gates; the channel groups of
  # synthant.yaml (identity 24, HDAs 8 each, motor) are switched off to keep traces small
  groups:
    motor: []
    hda_global: []
    hda_local: []
    identity: []
    encounter: []
    avoid_on: [act]
    chemo_on: [act]
    search_on: [act]
    confidence: [act]
  modules: [arena, contextual]
  # the module emits encounter / violation / missing / search / search_anchor events, the
  # arena goal / manipulation
  events: []
