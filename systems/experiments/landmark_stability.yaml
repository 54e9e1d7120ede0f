# Experiment (a), landmark stability learning (spec §4.1, Fig. 6, Table I; corrections §10).
#
# The full SyntheticAnt (body, reactive, adaptive, PI) plus the contextual layer, in arena A
# (3 x 3 m, nest (0.4, 0.5), feeder 2.5 m away at 35 deg, L1..L10 drawn from the seed
# alongside the nest->feeder route, §10.2). Run 1 explores with an empty memory and gets
# 3000 s (§10.1: the plain random walk needs a median ~240 s to find the odour, with a long
# tail); from its feeder contact on the LTM holds a nest->feeder vector and later runs are
# memory / vector guided, 300 s each. Before every run from run 2 on, L1..L9 are re-placed
# at random (>= 0.5 m from their previous position, >= 0.2 m from everything, §4.1 step 3);
# L10 never moves, so only L10's expectations are confirmed and its reliability r should
# stay high while the displaced landmarks' r decays (Table I).
#
#   neurosim run systems/experiments/landmark_stability.yaml --seed 3 -o /tmp/ls_3.h5
#
# Read out r per landmark: /modules/contextual/reliability (episodes x 24 hue channels, attr
# landmark_ids = channel labels hue_000 .. hue_345) with the arena's landmark_hue_deg (attr
# of /modules/arena) to map each landmark to its nearest hue channel.
#
# Deviations from §4.1, on purpose: there is no separate training block (runs 2..30 are all
# test runs with displacement) and no Ornstein-Uhlenbeck route noise (the model has none;
# exploration is the reactive layer's random walk). Reported figures need >= 40 seeds (§10.3).
neurosim: 1
name: landmark_stability
dt: 0.0333333333333
seed: 1
include:
  - ../synthant.yaml
  - ../synthant/contextual.yaml
episodes:
  count: 30
  first_timeout: 90000      # run 1: 3000 s (§10.1)
  timeout: 9000             # runs 2..30: 300 s (§1.1)
processes:
  arena:
    module:
      params:
        arena: {kind: A}
        manipulations:
          # from run 2 on, before every run: L1..L9 to random free places, L10 stays
          - {from_run: 2, displace: [L1, L2, L3, L4, L5, L6, L7, L8, L9],
             min_shift: 0.5, clearance: 0.2}
record:
  every: 1
  # per tick only small groups: the behaviour gates and the motor. The big channel groups
  # (identity: 24, HDAs: 8 each) of synthant.yaml are switched off; what the experiment
  # needs is in the modules: /modules/arena/pose (x, y, heading) per tick,
  # /modules/contextual/mode and position per tick, reliability per episode
  groups:
    motor: [act]
    hda_global: []
    hda_local: []
    identity: []
    encounter: [act]
    avoid_on: [act]
    chemo_on: [act]
    memory_on: [act]
    vector_on: [act]
    search_on: [act]
    confidence: [act]
  modules: [arena, contextual]
  # events: encounter onsets of the adaptive layer (kind adaptive_encounter, so they do not mix
  # with the module's richer encounter events); the module adds its own
  # encounter / violation / missing / search / sequence events, the arena goal / manipulation
  events:
    - {group: encounter_id, kind: adaptive_encounter, payload: [landmark_size]}
