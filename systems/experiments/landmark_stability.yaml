# Experiment (a), landmark stability learning (docs/model.md §4.1, Fig. 6, Table I; corrections §10).
#
# The full SyntheticAnt (body, reactive, adaptive, PI) plus the contextual layer, in arena A
# (3 x 3 m, nest (0.4, 0.5), feeder 2.5 m away at 35 deg, L1..L10 drawn from the seed
# alongside the nest->feeder route, §10.2). Protocol (§4.1):
#   runs 1..10   training, no manipulation, route noise sigma = 50 deg (§10.2). Run 1 explores
#                with an empty memory and gets 3000 s (§10.1); later runs 300 s.
#   runs 11..20  test runs: before each, L1..L9 are re-placed at random (>= 0.5 m from their
#                previous position, >= 0.2 m from everything); L10 never moves. Route noise
#                10 deg, the full model active (memory, eq. 12, Lévy searches, LTM writing).
# Readouts A / B / C (Table I, Fig. 6) are taken from the per-episode datasets at the end of
# runs 10, 15 and 20: /modules/contextual/reliability, t_ret and goal_vectors (columns
# L1..L10, attr landmark_ids) with the landmark positions /modules/arena/landmarks.
#
#   neurosim run systems/experiments/landmark_stability.yaml --seed 3 -o /tmp/ls_3.h5
#
# The §4.1 precondition (all 10 landmarks met in training, else up to 20 training runs) is
# handled by tools/reproduce_paper.py (synthant.paper.landmark_stability), which runs the
# training in legs and moves the test phase with
#   --set processes.arena.module.params.manipulations.0.from_run=N+1
#   --set processes.route_noise.module.params.training_runs=N
# Reported figures need >= 40 seeds (§10.3).
neurosim: 1
name: landmark_stability
dt: 0.0333333333333
seed: 1
include:
  - ../synthant.yaml         # the whole ant; this file adds the protocol
episodes:
  count: 20
  first_timeout: 90000      # run 1: 3000 s (§10.1)
  timeout: 9000             # runs 2..20: 300 s (§1.1)
processes:
  arena:
    module:
      params:
        arena: {kind: A}
        manipulations:
          # test runs: before every run from run 11 on, L1..L9 to random free places
          - {from_run: 11, displace: [L1, L2, L3, L4, L5, L6, L7, L8, L9],
             min_shift: 0.5, clearance: 0.2}
  route_noise:
    module:
      params: {training_runs: 10, training_sigma_deg: 50.0}
  contextual:
    module:
      params:
        # the arena's default hues ((j + 1/2) 36 deg snapped to the 15 deg hue channels):
        # names for the recorded columns
        landmarks: {L1: 15, L2: 60, L3: 90, L4: 120, L5: 165, L6: 195, L7: 240, L8: 270,
                    L9: 300, L10: 345}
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
    - {group: encounter_id, kind: adaptive_encounter, payload: [encounter_size]}
