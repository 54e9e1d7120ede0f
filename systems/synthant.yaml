# The SyntheticAnt (Mathews et al.; docs/model.md): the whole ant, its body and reactive and
# adaptive layers (systems/synthant/body.yaml) with the contextual layer on top
# (systems/synthant/contextual.yaml: STM/LTM memory, the memory answer of eqs. 1-10, expectation
# reinforcement of landmark reliability, the modified Lévy search).
#
# Ten foraging runs nest -> feeder in arena A: the first explores with an empty memory (up to
# 3000 s, docs/model.md §10.1), later runs are guided by what it stored, so the task resolution
# time falls. The experiments of the paper (systems/experiments/) include this file and add only
# their protocol.
#
#   neurosim run systems/synthant.yaml           # `make run`: prints each run's duration
#   neurosim plot traces/synthant.h5 --kind trajectory
neurosim: 1
name: synthant
dt: 0.0333333333333
seed: 1
include:
  - synthant/body.yaml
  - synthant/contextual.yaml
episodes:
  count: 10
  first_timeout: 90000      # run 1: 3000 s (docs/model.md §10.1)
  timeout: 9000             # runs 2..10: 300 s (docs/model.md §1.1)
record:
  # the contextual module writes the encounter events itself (identity, d, p_obs, ...); the
  # body's edge detector on encounter_id would write a second kind of "encounter" row
  events: []
