"""Connectivity expansion: pattern × arborization → synapses, reproducing IQR (docs/iqr.md §4).

A connection is expanded in two stages, exactly as IQR's ``ClsFEConnection::calculateArbPattern``
does:

1. The **pattern** gives an ordered list of (source point, target point) pairs in 1-based
   lattice coordinates. Points may be real-valued "projection points" (``PatternMapped``).
2. The **arborization** is applied around one end of each pair (the source end for direction
   ``RF``, the target end for ``PF``) and turns the pair into synapses. The other end is the
   cell at the rounded point (``np.rint``, IQR's ``lrint``: round half to even). Each synapse
   carries the Euclidean distance from its arborized cell to the real projection point,
   measured on unwrapped coordinates; cylinder wrapping and bounds filtering come after.

Synapse order is pattern pair order, then arborization cell order; it is part of the result
(states are recorded per synapse, and random draws follow it).

Random numbers (``rng``) are drawn in this order: first every ``ArbRandom`` cell (round by
round, see :class:`ArbRandom`), then one uniform per candidate cell for the
``initialization_probability`` test (none when p = 1, since the test cannot fail then). IQR
used an unseeded global ``rand()``; only the distributions are reproduced, not the stream.

Deviations from IQR, all where IQR crashes, hangs or reads garbage (``docs/iqr.md`` §8):
a sub-population without cells, a region starting outside its group and ``ArbRandom`` with
``count`` above the group size raise :class:`~neurosim.errors.BuildError` (so does
``one_to_one``, not an IQR type, between groups of different sizes); a pair whose rounded end
point is not a cell (possible only on sparse groups) is dropped; sparse groups filter
arborizations by their sites only (IQR also compares x with the x *extent*, which loses sites
when x_min > 1).

The package, by concept: :mod:`.subpopulations` (the cells a pattern side selects),
:mod:`.patterns` (the point pairs), :mod:`.cells` (IQR's rectangle and ellipse cell sets),
:mod:`.arborizations` (the cells around a pair's end) and :mod:`.expansion` (the two stages put
together: :func:`expand`). Importing it registers the patterns and arborizations.
"""

from .arborizations import (
    ArbAll,
    ArbEllipse,
    ArbEllipseWindow,
    Arborization,
    ArborizationParams,
    ArbRandom,
    ArbRect,
    ArbRectWindow,
)
from .cells import ellipse_cells, rect_cells
from .expansion import Synapses, expand
from .patterns import (
    Pattern,
    PatternAllToAll,
    PatternForeach,
    PatternMapped,
    PatternOneToOne,
    PatternPairs,
    PatternTuples,
    PointTuple,
)
from .subpopulations import MappedSubPopulation, SubPopulation

__all__ = [
    "ArbAll",
    "ArbEllipse",
    "ArbEllipseWindow",
    "ArbRandom",
    "ArbRect",
    "ArbRectWindow",
    "Arborization",
    "ArborizationParams",
    "MappedSubPopulation",
    "Pattern",
    "PatternAllToAll",
    "PatternForeach",
    "PatternMapped",
    "PatternOneToOne",
    "PatternPairs",
    "PatternTuples",
    "PointTuple",
    "SubPopulation",
    "Synapses",
    "ellipse_cells",
    "expand",
    "rect_cells",
]
