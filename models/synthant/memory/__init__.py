r"""The DAC contextual layer of the SyntheticAnt as an engine-free core (model.md §1.5, §2, §10).

:class:`ContextualMemory` holds the short-term memory (STM, a ring buffer of segments), the
long-term memory (LTM, a FIFO list of sequences), one reliability r and one retention time t_ret
per landmark identity, and the DAC triggers τ used for chaining. A neurosim Module calls it with
plain numpy arrays, once per event (encounter, goal) or per tick (missing check, memory answer):

.. code-block:: python

    mem = ContextualMemory(MemoryParams())
    mem.start_run(run)                                     # at the start of every foraging run
    res = mem.on_encounter(identity, e, p_obs, B, G, tick)  # one encounter event (after hysteresis)
    if res.stored: reset the local HDA B
    rec = mem.recall(e, tick)                               # matching, collectors, chaining
    ans = mem.memory_answer(rec)                            # eqs. 1-10 on the (γ, ψ) grid
    for miss in mem.check_missing(position, tick, perceived): ...   # F2-F4, every tick but odour
    mem.on_goal(B, G, tick)                                 # feeder contact: STM -> LTM; reset B

Frames and vectors: ``p_obs``, ``G`` and every position are 2-vectors in the path-integration
frame (nest at the origin). ``B`` is the local HDA set (N_h accumulator values), stored as is so
that HDA sets can be added (:func:`hda_path`, :func:`synthant.popcode.decode_vector`).

Decisions taken here (docs/model.md §1.5, §2.4, §2.6, §10):

* Segments store the perceived landmark position P as well as G (F1). P is the expectation of
  eq. 12, the target of the missing check, and the start of every path vector V = P_goal − P_j,
  where P_goal = G for the feeder segment.
* Reliability and retention time are tables per identity, shared by all segments (§1.5 default);
  a never-seen identity starts at r = 1.
* t_ret of identity L is the index of the latest run in which L was encountered
  (``t_ret_mode = "segment_last_seen"``), or the sequence's acquisition run (``"sequence_acq"``).
* Eq. 12 fires once per encounter event (a second call with the same identity and tick is the same
  event and is ignored), with the expectation of the most recently written LTM segment of L.
* τ decays lazily from the tick at which it was set, so no per-tick call is needed for it; the
  triggers are reset to 1 at the start of each run (tick counters may restart per episode).
* The path through the nest (Fig. 3C) is used when the goal segment is not on the recalled
  sequence (a landmark-to-landmark query); for the feeder goal it is always on the same sequence.

Modules: :mod:`.params` (MemoryParams), :mod:`.records` (segments, sequences, events, the HDA
path), :mod:`.mixture` (eqs. 1-10), :mod:`.store` (the memory). Their public names are imported
from here.
"""

from .mixture import (
    AnswerGrid,
    Component,
    MemoryAnswer,
    answer_from,
    components_from,
    mixture_density,
    sample_distance,
    variances,
)
from .params import MemoryParams
from .records import GOAL, EncounterResult, LTMSequence, Recalled, Segment, hda_path
from .store import ContextualMemory

__all__ = [
    "GOAL",
    "AnswerGrid",
    "Component",
    "ContextualMemory",
    "EncounterResult",
    "LTMSequence",
    "MemoryAnswer",
    "MemoryParams",
    "Recalled",
    "Segment",
    "answer_from",
    "components_from",
    "hda_path",
    "mixture_density",
    "sample_distance",
    "variances",
]
