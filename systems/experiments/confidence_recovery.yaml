# Experiment (b), confidence recovery versus search intensity θ (docs/model.md §4.2, Fig. 7; §10.3).
#
# Arena C and the manipulation protocol of experiment (c) (manipulation.yaml: runs 1-21
# unmanipulated, M1, M2 removed in run 22, restored in run 23), cut into legs so that one
# state per seed is branched into the θ conditions (the branches then share the seed's memory,
# arena and random streams up to the search, a paired design):
#
#   S=3; F=systems/experiments/confidence_recovery.yaml; D=/tmp/b_$S; TH=processes.contextual.module.params.search
#   neurosim run $F --seed $S --set episodes.count=21 --checkpoint $D/run21.pkl -o $D/runs01-21.h5
#   neurosim run $F --seed $S --restore $D/run21.pkl --set episodes.count=22 \
#                --checkpoint $D/run22.pkl -o $D/run22.h5                      # default θ
#   # low-confidence case: run 23, the first encounter of a restored (r ~ 0.3) landmark
#   # starts a search with the fixed θ
#   neurosim run $F --seed $S --restore $D/run22.pkl --set episodes.count=23 \
#                --set $TH.theta_fixed=16 --set $TH.theta_reading=dwell -o $D/lc_dwell_16.h5
#   # missing case: run 22 again from the run-21 state, its missing-landmark search with θ
#   neurosim run $F --seed $S --restore $D/run21.pkl --set episodes.count=22 \
#                --set $TH.theta_fixed=16 --set $TH.theta_reading=dwell -o $D/miss_dwell_16.h5
#
# for θ in {4, 8, 16} s and theta_reading in {dwell, reach}:
#   dwell  §3.1: θ is the dwell time per search anchor; the anchor steps Δ = 0.3 m towards the
#          nest after each window.
#   reach  our reading for Fig. 7 (§10.3): every window lasts reach_window = 8 s and θ sets
#          how far the anchor steps back per window, Δ·θ/8 (0.15, 0.3, 0.6 m): a more
#          intense search gets back to familiar terrain, where con can rise, sooner.
# `--restore` with a changed search parameter works: the build layout does not depend on it,
# and the search keeps the parameters of the restoring build (synthant.levy: load_state keeps
# the receiver's params; tests/synthant/test_paper_confidence.py checks that the branch uses
# the new θ and that two branches with the same θ are bit-identical).
#
# The same legs in-process, with the extraction, criteria and Fig. 7:
#
#   python -m synthant.paper.confidence_recovery 1 2 3 -o /tmp/b     # seeds 1-3
#
# Per condition it records con(t) from the search's onset for 120 s (the `confidence` group
# while `search_on` is 1, then the value the search ended with) and T_ε, the time from the
# search's start to its end with con > ε = 0.6 (the `search` end event, ended = confident);
# criteria b1, b2 and Fig. 7: models/synthant/paper/confidence_recovery/. Reported figures
# need >= 40 seeds (§10.3).
neurosim: 1
name: confidence_recovery
dt: 0.0333333333333
seed: 1
include:
  - manipulation.yaml
episodes:
  count: 23                 # the whole protocol up to the low-confidence run; legs cut it
processes:
  contextual:
    module:
      params:
        search:
          theta_fixed: null     # the θ of the condition (s), set per branch
          theta_reading: dwell  # dwell (§3.1) | reach (the proposed reading)
