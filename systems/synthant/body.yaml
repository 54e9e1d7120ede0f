# The SyntheticAnt's body and lower layers only (Mathews et al.; docs/model.md): the world and
# its sensors, the reactive and adaptive layers and path integration, without the contextual
# layer. It forages at random, avoiding walls and following the feeder's odour; the whole ant
# (with memory, expectation reinforcement and the Lévy search) is systems/synthant.yaml.
#
#   neurosim run systems/synthant/body.yaml          # forages for 5 runs in arena A
#   neurosim plot traces/body.h5 --kind trajectory
neurosim: 1
name: synthant_body
dt: 0.0333333333333
seed: 1
include:
  - world.yaml
  - reactive.yaml
  - adaptive.yaml
  - pi.yaml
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
