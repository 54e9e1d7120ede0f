"""Arborizations (docs/iqr.md §4.3, §11.4): the candidate cells around one end of each pattern pair.

IQR's ``rect``, ``ellipse``, their ``*_window`` differences, ``random`` and ``all``; each
registers itself under its YAML name. :func:`~.expansion.expand` then applies the
``initialization_probability`` test, the distances, wrapping and bounds.
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field

from ...errors import BuildError
from ..base import Params as BaseParams
from ..registry import ARBORIZATIONS
from ..topology import Topology
from .cells import ellipse_cells, in_ellipse, in_rect, rect_cells

__all__ = [
    "ArbAll",
    "ArbEllipse",
    "ArbEllipseWindow",
    "ArbRandom",
    "ArbRect",
    "ArbRectWindow",
    "Arborization",
    "ArborizationParams",
]

#: ``(pair, x, y)``: int64 candidate cells, pair-major (unwrapped, unfiltered)
CellLists = tuple[np.ndarray, np.ndarray, np.ndarray]


class ArborizationParams(BaseParams):
    """Parameters every arborization has.

    Parameters
    ----------
    direction : {"RF", "PF"}, default "RF"
        ``RF`` (receptive field, fan-in): the arborization is applied in the *source* group
        around the real source point; the post cell is the target point rounded (``rint``).
        ``PF`` (projective field, fan-out): applied in the *target* group around the target
        point; the pre cell is the rounded source point.
    initialization_probability : float in [0, 1], default 1
        Each candidate cell is kept if ``rint(100·U) <= 100·p`` with U uniform: so p = 0
        still keeps about 0.5 % of the cells, as in IQR.
    """

    direction: Literal["RF", "PF"] = "RF"
    initialization_probability: float = Field(1.0, ge=0.0, le=1.0)


class Arborization:
    """Base class of arborizations: ``cells`` lists the candidate cells around each centre."""

    type_name: ClassVar[str]
    Params: ClassVar[type[ArborizationParams]] = ArborizationParams

    @classmethod
    def cells(
        cls, p: Any, cx: npt.ArrayLike, cy: npt.ArrayLike, topo: Topology,
        rng: np.random.Generator,
    ) -> CellLists:
        """Return ``(pair, x, y)`` int64 candidate cells (unwrapped, unfiltered), pair-major.

        ``p`` is the type's validated ``Params``; ``cx``, ``cy`` the (P,) real centres.
        """
        raise NotImplementedError

    @classmethod
    def most_cells(cls, p: Any, home: Topology, integral: bool) -> int:
        """Return the most candidate cells :meth:`cells` lists for one pair.

        For the memory estimate of a build (:mod:`neurosim.build.estimate`), in closed form:
        by default every cell of the group, once. ``integral``: the centres are lattice
        points (:attr:`Pattern.integral`).
        """
        return home.size

    @staticmethod
    def kept(p: Any) -> float:
        """Return the expected fraction of candidates the ``initialization_probability`` keeps."""
        q = p.initialization_probability
        return 1.0 if q >= 1.0 else min(1.0, (np.floor(q * 100.0) + 0.5) / 100.0)


def _span(width: int, integral: bool) -> int:
    """Most integers in [c - w/2, c + w/2]: w, or w + 1 (an even w at an integral c)."""
    return 2 * (width // 2) + 1 if integral else width + 1


class _Shape(Arborization):
    """The cells of one shape of ``width`` × ``height`` around each centre."""

    class Params(ArborizationParams):
        """Width and height of the shape."""

        width: int = Field(1, ge=1)
        height: int = Field(1, ge=1)

    @staticmethod
    def shape(
        cx: npt.ArrayLike, cy: npt.ArrayLike, width: float, height: float
    ) -> CellLists:
        """Return the shape's cells around each centre (a function of :mod:`.cells`)."""
        raise NotImplementedError

    @classmethod
    def cells(
        cls, p: Any, cx: npt.ArrayLike, cy: npt.ArrayLike, topo: Topology,
        rng: np.random.Generator,
    ) -> CellLists:
        """Return the shape's cells around each centre."""
        return cls.shape(cx, cy, float(p.width), float(p.height))

    @classmethod
    def most_cells(cls, p: Any, home: Topology, integral: bool) -> int:
        """Return the cells of the bounding rectangle (see :func:`_span`)."""
        return _span(p.width, integral) * _span(p.height, integral)


class _Window(Arborization):
    """The cells of an outer shape minus those inside an inner one (IQR's window types)."""

    class Params(ArborizationParams):
        """Inner and outer sizes of the window."""

        inner_width: int = Field(0, ge=0)
        inner_height: int = Field(0, ge=0)
        outer_width: int = Field(1, ge=1)
        outer_height: int = Field(1, ge=1)

    @staticmethod
    def shape(
        cx: npt.ArrayLike, cy: npt.ArrayLike, width: float, height: float
    ) -> CellLists:
        """Return the shape's cells around each centre (a function of :mod:`.cells`)."""
        raise NotImplementedError

    @staticmethod
    def inside(
        pair: np.ndarray, x: np.ndarray, y: np.ndarray, cx: np.ndarray, cy: np.ndarray,
        width: float, height: float,
    ) -> np.ndarray:
        """Return whether each cell lies in its pair's inner shape (a function of :mod:`.cells`)."""
        raise NotImplementedError

    @classmethod
    def cells(
        cls, p: Any, cx: npt.ArrayLike, cy: npt.ArrayLike, topo: Topology,
        rng: np.random.Generator,
    ) -> CellLists:
        """Return the window's cells around each centre."""
        cx = np.asarray(cx, dtype=np.float64)
        cy = np.asarray(cy, dtype=np.float64)
        pair, x, y = cls.shape(cx, cy, float(p.outer_width), float(p.outer_height))
        out = ~cls.inside(pair, x, y, cx, cy, float(p.inner_width), float(p.inner_height))
        return pair[out], x[out], y[out]

    @classmethod
    def most_cells(cls, p: Any, home: Topology, integral: bool) -> int:
        """Return the cells of the outer shape's bounding rectangle (see :func:`_span`)."""
        return _span(p.outer_width, integral) * _span(p.outer_height, integral)


@ARBORIZATIONS.register("rect")
class ArbRect(_Shape):
    """IQR ``ArbRect``: the cells of a width × height rectangle around the centre.

    Parameters
    ----------
    width, height : int >= 1, default 1
    direction, initialization_probability
        See :class:`ArborizationParams`.

    Notes
    -----
    x ∈ [⌈c_x - w/2⌉, ⌊c_x + w/2⌋], y ∈ [⌈c_y - h/2⌉, ⌊c_y + h/2⌋], x outermost. So 1×1 at
    an integer centre is one cell, at a half-integer centre (``mapped`` 2→4) two per axis;
    2×2 at an integer centre is 3×3. See :func:`~.cells.rect_cells`.
    """

    class Params(_Shape.Params):
        """Parameters of ``rect``."""

    shape = staticmethod(rect_cells)


@ARBORIZATIONS.register("ellipse")
class ArbEllipse(_Shape):
    """IQR ``ArbEllipse``: the cells of a width × height ellipse around the centre.

    Parameters
    ----------
    width, height : int >= 1, default 1
    direction, initialization_probability
        See :class:`ArborizationParams`.

    Notes
    -----
    For each x of the rectangle's x-range, ξ is the offset from the middle of the integer
    x-range and y ∈ [⌈c_y - η⌉, ⌊c_y + η⌋] with η = (h/2)·√(1 - ξ²/(w/2)²). 3×3 gives 9
    cells, 5×5 gives 21. See :func:`~.cells.ellipse_cells`.
    """

    class Params(_Shape.Params):
        """Parameters of ``ellipse``."""

    shape = staticmethod(ellipse_cells)


@ARBORIZATIONS.register("rect_window")
class ArbRectWindow(_Window):
    """IQR ``ArbRectWindow``: the outer rectangle minus the inner rectangle.

    Parameters
    ----------
    inner_width, inner_height : int >= 0, default 0
        IQR ``innerwidth`` / ``innerheight``.
    outer_width, outer_height : int >= 1, default 1
        IQR ``outerwidth`` / ``outerheight``.
    direction, initialization_probability
        See :class:`ArborizationParams`.

    Notes
    -----
    Set difference in the outer rectangle's order. The default inner 0×0 removes the centre
    cell when the centre is a lattice point and nothing otherwise. An inner rectangle at
    least as large as the outer one leaves no cells.
    """

    class Params(_Window.Params):
        """Parameters of ``rect_window``."""

    shape = staticmethod(rect_cells)
    inside = staticmethod(in_rect)


@ARBORIZATIONS.register("ellipse_window")
class ArbEllipseWindow(_Window):
    """IQR ``ArbEllipseWindow``: the outer ellipse minus the inner ellipse.

    Parameters
    ----------
    inner_width, inner_height : int >= 0, default 0
    outer_width, outer_height : int >= 1, default 1
    direction, initialization_probability
        See :class:`ArborizationParams`.

    Notes
    -----
    Set difference in the outer ellipse's order. An inner width of 0 removes nothing (IQR's
    ellipse of width 0 is empty).
    """

    class Params(_Window.Params):
        """Parameters of ``ellipse_window``."""

    shape = staticmethod(ellipse_cells)
    inside = staticmethod(in_ellipse)


@ARBORIZATIONS.register("random")
class ArbRandom(Arborization):
    """IQR ``ArbRandom``: ``count`` distinct random cells of the whole group, per pair.

    Parameters
    ----------
    count : int >= 0, default 1
        Must not exceed the group size (IQR loops forever then; here it is a
        :class:`~neurosim.errors.BuildError`).
    direction, initialization_probability
        See :class:`ArborizationParams`.

    Notes
    -----
    Cell indices are drawn as ``rint(U·(N - 1))`` (so the first and last cell are half as
    likely per draw) and a draw is kept if that index is new for the pair; the cells come
    out in the order they were accepted. They do not depend on the centre, but distances
    are still measured to it. Draws are made in rounds: each round draws, for every pair
    still short of ``count`` in pair order, exactly as many values as it still needs, so no
    draw is wasted and each pair sees the same sequential accept-if-new process as IQR.
    """

    class Params(ArborizationParams):
        """Parameters of ``random``."""

        count: int = Field(1, ge=0)

    @classmethod
    def cells(
        cls, p: Any, cx: npt.ArrayLike, cy: npt.ArrayLike, topo: Topology,
        rng: np.random.Generator,
    ) -> CellLists:
        """Return ``count`` distinct random cells for each centre."""
        pair, idx = _distinct_draws(len(np.atleast_1d(cx)), p.count, topo.size, rng)
        xy = topo.coords()[idx]
        return pair, xy[:, 0], xy[:, 1]

    @classmethod
    def most_cells(cls, p: Any, home: Topology, integral: bool) -> int:
        """Return ``count``."""
        return int(p.count)


#: largest pairs × cells product for which ArbRandom tracks draws in a dense table
_DENSE_SEEN_LIMIT = 50_000_000


def _distinct_draws(
    n_pairs: int, count: int, n_cells: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(pair, cell)``: ``count`` distinct cell indices per pair, in acceptance order."""
    if count > n_cells:
        raise BuildError(
            f"random arborization: count {count} exceeds the group size {n_cells} "
            "(IQR would loop forever)"
        )
    if count == 0 or n_pairs == 0:
        empty = np.empty(0, dtype=np.int64)
        return empty, empty
    need = np.full(n_pairs, count, dtype=np.int64)
    active = np.arange(n_pairs, dtype=np.int64)
    dense = n_pairs * n_cells <= _DENSE_SEEN_LIMIT
    seen_table = np.zeros(n_pairs * n_cells if dense else 0, dtype=bool)
    # Otherwise the accepted keys of each round, sorted: querying every chunk costs
    # O(draws · log) per round, where merging them into one set would cost O(all) per round.
    seen_chunks: list[np.ndarray] = []
    got_pair: list[np.ndarray] = []
    got_cell: list[np.ndarray] = []
    span = float(n_cells - 1)
    while active.size:
        dpair = np.repeat(active, need[active])
        val = np.rint(rng.random(dpair.size) * span).astype(np.int64)
        key = dpair * n_cells + val
        # Accept a draw if it is the first of its value in this round and not seen before.
        _, first = np.unique(key, return_index=True)
        new = np.zeros(key.size, dtype=bool)
        new[first] = True
        if dense:
            new &= ~seen_table[key]
            seen_table[key[new]] = True
        else:
            for chunk in seen_chunks:
                pos = np.minimum(np.searchsorted(chunk, key), len(chunk) - 1)
                new &= chunk[pos] != key
            if new.any():
                seen_chunks.append(np.sort(key[new]))
        got_pair.append(dpair[new])
        got_cell.append(val[new])
        need -= np.bincount(dpair[new], minlength=n_pairs)
        active = active[need[active] > 0]
    pair = np.concatenate(got_pair)
    cell = np.concatenate(got_cell)
    # Rounds were appended in order and each round is pair-sorted in draw order, so a stable
    # sort by pair gives every pair its cells in acceptance order.
    order = np.argsort(pair, kind="stable")
    return pair[order], cell[order]


@ARBORIZATIONS.register("all")
class ArbAll(Arborization):
    """IQR ``ArbAll``: every cell of the group, for every pair, in index order.

    Parameters
    ----------
    direction, initialization_probability
        See :class:`ArborizationParams`.

    Notes
    -----
    Independent of the centre (distances are still measured to it). On a sparse group these
    are its sites.
    """

    class Params(ArborizationParams):
        """Parameters of ``all``."""

    @classmethod
    def cells(
        cls, p: Any, cx: npt.ArrayLike, cy: npt.ArrayLike, topo: Topology,
        rng: np.random.Generator,
    ) -> CellLists:
        """Return all cells for each centre."""
        n_pairs = len(np.atleast_1d(cx))
        xy = topo.coords()
        pair = np.repeat(np.arange(n_pairs, dtype=np.int64), len(xy))
        return pair, np.tile(xy[:, 0], n_pairs), np.tile(xy[:, 1], n_pairs)
