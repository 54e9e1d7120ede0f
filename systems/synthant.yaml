# The SyntheticAnt (Mathews et al.; described in docs/model.md): body and world, reactive and
# adaptive layers and path integration. The contextual layer (memory, expectation
# reinforcement, Lévy search) comes on top of these in systems/experiments/.
#
#   neurosim run systems/synthant.yaml          # forages for 5 runs in arena A
#   neurosim plot traces/synthant.h5 --kind trajectory
neurosim: 1
name: synthant
dt: 0.0333333333333
seed: 1
include:
  - synthant/world.yaml
  - synthant/reactive.yaml
  - synthant/adaptive.yaml
  - synthant/pi.yaml
episodes:
  count: 5
  timeout: 9000             # 300 s per run (docs/model.md §1.1)
record:
  every: 1
  groups:
    motor: [act]
    hda_global: [act]
    hda_local: [act]
    encounter: [act]
    identity: [act]
    avoid_on: [act]
    chemo_on: [act]
  events:                   # one /events row per encounter onset, with the identity seen
    - {group: encounter_id, kind: encounter, payload: [encounter_size]}
