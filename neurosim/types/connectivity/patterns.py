"""Patterns (iqr.md §4.2, §11.3): the ordered (source point, target point) pairs of a connection.

IQR's ``mapped``, ``foreach`` and ``tuples``, plus ``one_to_one`` and ``all_to_all``; each
registers itself under its YAML name.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import Field

from ...errors import BuildError
from ..base import Params as BaseParams
from ..registry import PATTERNS
from ..topology import Topology
from .cells import rect_cells
from .subpopulations import (
    Cells,
    MappedSubPopulation,
    PointList,
    SubPopulation,
    box,
    count_cells,
    drop_outside,
    points_array,
    resolve,
    subpop_field,
)

__all__ = [
    "Pattern",
    "PatternAllToAll",
    "PatternForeach",
    "PatternMapped",
    "PatternOneToOne",
    "PatternPairs",
    "PatternTuples",
    "PointTuple",
]


@dataclass(frozen=True)
class PatternPairs:
    """The ordered (source point, target point) pairs a pattern produces.

    Attributes
    ----------
    sx, sy, tx, ty : numpy.ndarray
        float64 (P,) 1-based lattice coordinates; integral except for projection points.
    """

    sx: np.ndarray
    sy: np.ndarray
    tx: np.ndarray
    ty: np.ndarray

    def __len__(self) -> int:
        return len(self.sx)


def _pairs(sxy: np.ndarray, txy: np.ndarray) -> PatternPairs:
    f = np.float64
    return PatternPairs(
        sxy[:, 0].astype(f), sxy[:, 1].astype(f), txy[:, 0].astype(f), txy[:, 1].astype(f)
    )


def _product(sxy: np.ndarray, txy: np.ndarray) -> PatternPairs:
    """Cartesian product, source outermost (IQR ``expandXXX``)."""
    ns, nt = len(sxy), len(txy)
    return _pairs(np.repeat(sxy, nt, axis=0), np.tile(txy, (ns, 1)))


class Pattern:
    """Base class of patterns: ``pairs`` turns two topologies into ordered point pairs."""

    type_name: ClassVar[str]
    Params: ClassVar[type[BaseParams]] = BaseParams
    #: whether every pair joins two lattice points (no real projection points): an
    #: arborization around an integral centre spans fewer cells (see :meth:`count`)
    integral: ClassVar[bool] = False

    @staticmethod
    def pairs(p: Any, src: Topology, tgt: Topology) -> PatternPairs:
        """Return the (source point, target point) pairs, in IQR's order.

        ``p`` is the type's validated ``Params``.
        """
        raise NotImplementedError

    @staticmethod
    def count(p: Any, src: Topology, tgt: Topology) -> int | None:
        """Return the number of pairs, or an upper bound, without listing them.

        For the memory estimate of a build (:mod:`neurosim.build.estimate`): the groups'
        sizes are untrusted, so this is closed form. ``None``: not known without expanding
        (the estimate then leaves the connection out).
        """
        return None


@PATTERNS.register("mapped")
class PatternMapped(Pattern):
    """IQR ``PatternMapped``: the smaller sub-population mapped onto the larger one.

    Parameters
    ----------
    mode : {"center", "all"}, default "center"
        IQR's ``type`` attribute.
    source, target : MappedSubPopulation, default "all"
        ``all`` or ``{region: [xstart, ystart, width, height]}``.

    Notes
    -----
    Let the source box be W_s×H_s with offset (ox_s, oy_s) (0 for ``all``,
    (xstart - 1, ystart - 1) for a region after IQR's shift/shrink), the target likewise.
    If W_s·H_s > W_t·H_t the source is larger: with r_x = W_s/W_t, r_y = H_s/H_t, iterate over
    the target cells (x_t, y_t); with x' = x_t - x_first + 1 (relative to the first cell of
    the list) the source projection point is X = ((x' - ½)·r_x + ½) + ox_s, Y likewise.
    Otherwise (target larger *or equal*) the roles swap: r = target/source and the iteration
    runs over the source cells, projecting into the target box.

    * ``center``: one pair (real projection point, integer cell) per cell of the smaller side.
    * ``all``: for each cell of the smaller side, one pair per integer cell of the rectangle
      of size rint(r_x)×rint(r_y) centred on the projection point (rectangle rule of
      :func:`rect_cells`, x outermost; on a sparse group only its sites).

    Examples: 2→4 gives projection points 1.5 and 3.5 (RF post cells rint → 2 and 4); 4→2
    gives source points 1.5 and 3.5 around which the arborization is applied; equal sizes map
    cell k to cell k.

    On a sparse group ``all`` uses the extents as W and H and, as in IQR, x' is relative to the
    first *site*; a pair whose rounded end point is not a site is dropped by :func:`expand`.
    """

    class Params(BaseParams):
        """Parameters of ``mapped``."""

        mode: Literal["center", "all"] = "center"
        source: MappedSubPopulation = subpop_field()
        target: MappedSubPopulation = subpop_field()

    @staticmethod
    def pairs(p: Params, src: Topology, tgt: Topology) -> PatternPairs:
        """Return the mapped pairs (see the class notes)."""
        s = resolve(p.source, src, "source")
        t = resolve(p.target, tgt, "target")
        if s.width * s.height > t.width * t.height:
            fine, coarse = _map_into(p.mode, s, src, t)
            return _pairs(fine, coarse)
        fine, coarse = _map_into(p.mode, t, tgt, s)
        return _pairs(coarse, fine)

    @staticmethod
    def count(p: Params, src: Topology, tgt: Topology) -> int:
        """Return the cells of the smaller side, times the rectangle of ``all`` (a bound)."""
        (sw, sh), (tw, th) = box(p.source, src, "source"), box(p.target, tgt, "target")
        if sw * sh > tw * th:
            coarse, rx, ry = count_cells(p.target, tgt, "target"), sw / tw, sh / th
        else:
            coarse, rx, ry = count_cells(p.source, src, "source"), tw / sw, th / sh
        if p.mode == "center":
            return coarse
        return coarse * (int(np.rint(rx)) + 1) * (int(np.rint(ry)) + 1)


def _map_into(
    mode: str, fine: Cells, fine_topo: Topology, coarse: Cells
) -> tuple[np.ndarray, np.ndarray]:
    """Return the ``(fine point, coarse cell)`` pairs of ``mapped`` (the same rule either way).

    Each cell of the smaller side (coarse) is projected into the larger one (fine); ``center``
    pairs it with that point, ``all`` with the cells of the projection's rectangle that are
    sites of ``fine_topo``.
    """
    rx, ry = fine.width / coarse.width, fine.height / coarse.height
    x, y = _project(coarse.xy, rx, ry, fine.xoff, fine.yoff)
    if mode == "center":
        return np.column_stack([x, y]), coarse.xy
    pair, cx, cy = rect_cells(x, y, float(np.rint(rx)), float(np.rint(ry)))
    pair, cx, cy = _keep_sites(fine_topo, pair, cx, cy)
    return np.column_stack([cx, cy]), coarse.xy[pair]


def _project(
    xy: np.ndarray, rx: float, ry: float, xoff: int, yoff: int
) -> tuple[np.ndarray, np.ndarray]:
    # Same operation order as IQR, so the projection points are bit-identical.
    xp = (xy[:, 0] - xy[0, 0] + 1).astype(np.float64)
    yp = (xy[:, 1] - xy[0, 1] + 1).astype(np.float64)
    return ((xp - 0.5) * rx) + 0.5 + xoff, ((yp - 0.5) * ry) + 0.5 + yoff


def _keep_sites(
    topo: Topology, pair: np.ndarray, x: np.ndarray, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if topo.points is None:
        return pair, x, y
    keep = topo.index_of(x, y) >= 0
    return pair[keep], x[keep], y[keep]


@PATTERNS.register("foreach")
class PatternForeach(Pattern):
    """IQR ``PatternForeach``: every source cell paired with every target cell.

    Parameters
    ----------
    source, target : SubPopulation, default "all"
        ``all``, ``{region: [...]}`` or ``{points: [[x, y], ...]}``.

    Notes
    -----
    The Cartesian product of the two sub-populations, source outermost, giving integer pairs.
    With ``rect`` 1×1 this is all-to-all; larger arborizations add synapses per pair.
    """

    integral = True

    class Params(BaseParams):
        """Parameters of ``foreach``."""

        source: SubPopulation = subpop_field()
        target: SubPopulation = subpop_field()

    @staticmethod
    def pairs(p: Params, src: Topology, tgt: Topology) -> PatternPairs:
        """Return the product of the two sub-populations."""
        return _product(resolve(p.source, src, "source").xy, resolve(p.target, tgt, "target").xy)

    @staticmethod
    def count(p: Params, src: Topology, tgt: Topology) -> int:
        """Return the product of the two sub-populations' sizes."""
        return count_cells(p.source, src, "source") * count_cells(p.target, tgt, "target")


class PointTuple(BaseParams):
    """One tuple of ``PatternTuples``: ``{source: [[x, y], ...], target: [[x, y], ...]}``."""

    source: PointList
    target: PointList


@PATTERNS.register("tuples")
class PatternTuples(Pattern):
    """IQR ``PatternTuples``: explicit (source list × target list) tuples.

    Parameters
    ----------
    tuples : list of PointTuple
        ``[{source: [[x, y], ...], target: [[x, y], ...]}, ...]``, at least one.

    Notes
    -----
    For each tuple, the product of its source list × target list, in list order (repeats
    kept, as IQR does); the tuples are concatenated in order. Points beyond their group
    (x > W or y > H, or not a site of a sparse group) are dropped with a warning, and tuples
    left with an empty side are removed (IQR); if no tuple is left the connection is a
    :class:`~neurosim.errors.BuildError`.
    """

    integral = True

    class Params(BaseParams):
        """Parameters of ``tuples``."""

        tuples: Annotated[list[PointTuple], Field(min_length=1)]

    @staticmethod
    def pairs(p: Params, src: Topology, tgt: Topology) -> PatternPairs:
        """Return the concatenated products of the tuples."""
        parts = []
        for k, tup in enumerate(p.tuples):
            sp = points_array(tup.source, f"tuple {k} source")
            tp = points_array(tup.target, f"tuple {k} target")
            sp = sp[drop_outside(sp, src, f"tuple {k} source") >= 0]
            tp = tp[drop_outside(tp, tgt, f"tuple {k} target") >= 0]
            if len(sp) and len(tp):
                parts.append(_product(sp, tp))
        if not parts:
            raise BuildError("tuples: no tuple has points inside both groups")
        return PatternPairs(
            *(np.concatenate([getattr(q, a) for q in parts]) for a in ("sx", "sy", "tx", "ty"))
        )

    @staticmethod
    def count(p: Params, src: Topology, tgt: Topology) -> int:
        """Return the sum of the tuples' products (points outside the groups included)."""
        return sum(len(t.source) * len(t.target) for t in p.tuples)


@PATTERNS.register("one_to_one")
class PatternOneToOne(Pattern):
    """Cell i of the source paired with cell i of the target (not an IQR type).

    No parameters. The groups must have the same number of cells; their shapes may differ
    (cells are matched by index). With equal shapes it equals IQR's ``mapped`` ``center``.
    """

    integral = True

    class Params(BaseParams):
        """``one_to_one`` takes no parameters."""

    @staticmethod
    def pairs(p: Params, src: Topology, tgt: Topology) -> PatternPairs:
        """Return the index-matched pairs."""
        if src.size != tgt.size:
            raise BuildError(
                f"one_to_one needs groups of equal size (source has {src.size} cells, "
                f"target {tgt.size})"
            )
        return _pairs(src.coords(), tgt.coords())

    @staticmethod
    def count(p: Params, src: Topology, tgt: Topology) -> int:
        """Return the size of the source."""
        return src.size


@PATTERNS.register("all_to_all")
class PatternAllToAll(Pattern):
    """Every source cell paired with every target cell: ``foreach`` with ``all`` × ``all``.

    No parameters. Pairs are source-major (all targets of source cell 0 first).
    """

    integral = True

    class Params(BaseParams):
        """``all_to_all`` takes no parameters."""

    @staticmethod
    def pairs(p: Params, src: Topology, tgt: Topology) -> PatternPairs:
        """Return the product of all cells."""
        return _product(src.coords(), tgt.coords())

    @staticmethod
    def count(p: Params, src: Topology, tgt: Topology) -> int:
        """Return the product of the sizes."""
        return src.size * tgt.size
