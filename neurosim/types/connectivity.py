"""Connectivity expansion: pattern × arborization → synapses, reproducing IQR (iqr.md §4).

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

Deviations from IQR, all where IQR crashes, hangs or reads garbage (``reference/iqr.md`` §8):
a sub-population without cells, a region starting outside its group and ``ArbRandom`` with
``count`` above the group size raise :class:`~neurosim.errors.BuildError` (so does
``one_to_one``, not an IQR type, between groups of different sizes); a pair whose rounded end
point is not a cell (possible only on sparse groups) is dropped; sparse groups filter
arborizations by their sites only (IQR also compares x with the x *extent*, which loses sites
when x_min > 1).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PositiveInt,
    ValidationError,
    model_serializer,
    model_validator,
)

from ..errors import BuildError
from .base import Params as BaseParams
from .registry import ARBORIZATIONS, PATTERNS
from .topology import Topology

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

# Lists, not tuples: the spec layer validates YAML in strict mode, which accepts only lists.
#: 1-based lattice point ``[x, y]``
Point = Annotated[list[PositiveInt], Field(min_length=2, max_length=2)]
#: ``[xstart, ystart, width, height]``, 1-based start
RegionBox = Annotated[list[PositiveInt], Field(min_length=4, max_length=4)]
PointList = Annotated[list[Point], Field(min_length=1)]

_SUBPOP_FORMS = "'all', {region: [xstart, ystart, width, height]} or {points: [[x, y], ...]}"
_MAPPED_FORMS = "'all' or {region: [xstart, ystart, width, height]}"


# =============================================================================================
# Sub-populations (IQR §4.1)
# =============================================================================================


def _schema_with_all(schema: dict[str, Any]) -> None:
    # The bare string ``all`` is handled by a before-validator, so add it to the JSON schema.
    obj = dict(schema)
    schema.clear()
    schema.update({"title": obj.get("title"), "anyOf": [{"const": "all"}, obj]})


class MappedSubPopulation(BaseParams):
    """A sub-population as ``PatternMapped`` accepts it: ``all`` or a region.

    YAML forms: ``all`` (IQR ``<All/>``) or ``{region: [xstart, ystart, width, height]}``
    (IQR ``<Region>``, 1-based start, all four >= 1).

    Semantics (IQR §4.1, ``checkNfixPatternBoundaries``): a region overhanging the right or
    bottom edge is shifted back in (``xstart = W - width + 1``), and shrunk to the group when it
    is wider (``xstart = 1, width = W``); y likewise. A region that *starts* outside the group
    is a :class:`~neurosim.errors.BuildError`. Cells are listed row-major.
    """

    model_config = ConfigDict(json_schema_extra=_schema_with_all)

    region: RegionBox | None = None

    _forms: ClassVar[str] = _MAPPED_FORMS

    @model_validator(mode="before")
    @classmethod
    def _from_yaml(cls, value: Any) -> Any:
        # ``all`` is a bare string in YAML; every other form is a one-key mapping.
        if isinstance(value, str):
            if value == "all":
                return {}
            raise ValueError(f"expected {cls._forms} (got {value!r})")
        if isinstance(value, Mapping) and not value:
            raise ValueError(f"expected {cls._forms} (got an empty mapping)")
        if isinstance(value, Mapping) and "points" in value and "points" not in cls.model_fields:
            raise ValueError(f"expected {cls._forms}; point lists need the 'foreach' pattern")
        if not isinstance(value, Mapping | BaseModel):
            raise ValueError(f"expected {cls._forms} (got {value!r})")
        return value

    @model_serializer(mode="wrap")
    def _to_yaml(self, handler):
        data = handler(self)
        kept = {k: v for k, v in data.items() if v is not None}
        return kept or "all"

    @property
    def kind(self) -> str:
        """``"all"``, ``"region"`` or ``"points"``."""
        if self.region is not None:
            return "region"
        if getattr(self, "points", None) is not None:
            return "points"
        return "all"


class SubPopulation(MappedSubPopulation):
    """A sub-population for ``PatternForeach``: ``all``, a region or a list of points.

    YAML forms: ``all``, ``{region: [xstart, ystart, width, height]}`` or
    ``{points: [[x, y], ...]}`` (IQR ``<List>``).

    Semantics: ``all`` and ``region`` as in :class:`MappedSubPopulation`. A point list selects
    the group's cells that are in the list, **in the group's index order** with repeats
    collapsed (IQR intersects the full cell list with the list). Points beyond the group
    (x > W or y > H, or not a site of a sparse group) are dropped with a warning, as IQR does;
    if none is left the connection is a :class:`~neurosim.errors.BuildError`.
    """

    points: PointList | None = None

    _forms: ClassVar[str] = _SUBPOP_FORMS

    @model_validator(mode="after")
    def _one_form(self) -> SubPopulation:
        if self.region is not None and self.points is not None:
            raise ValueError("give either region or points, not both")
        return self


def _subpop_field() -> Any:
    # ``all`` is the default; validate_default turns the string into the model.
    return Field(default="all", validate_default=True)


@dataclass(frozen=True)
class _Cells:
    """A resolved sub-population: its cells and the box IQR's mapping uses."""

    xy: np.ndarray  # (n, 2) int64 cells in list order
    width: int
    height: int
    xoff: int
    yoff: int


def _fix_region(box: tuple[int, int, int, int], topo: Topology, role: str) -> tuple[int, ...]:
    """IQR's ``checkNfixPatternBoundaries`` for a region (shift, then shrink)."""
    xs, ys, w, h = (int(v) for v in box)
    if min(xs, ys, w, h) < 1:
        raise BuildError(f"{role} region {list(box)}: all four values must be >= 1")
    if xs > topo.width or ys > topo.height:
        raise BuildError(
            f"{role} region {list(box)} starts outside the group "
            f"({topo.width}x{topo.height}); xstart must be <= {topo.width} "
            f"and ystart <= {topo.height}"
        )
    if xs - 1 + w > topo.width:
        xs = topo.width - w + 1
        if xs < 1:
            xs, w = 1, topo.width
    if ys - 1 + h > topo.height:
        ys = topo.height - h + 1
        if ys < 1:
            ys, h = 1, topo.height
    return xs, ys, w, h


def _points_array(points, role: str) -> np.ndarray:
    pts = np.asarray(points, dtype=np.int64).reshape(-1, 2)
    if (pts < 1).any():
        bad = pts[(pts < 1).any(axis=1)][0]
        raise BuildError(f"{role} point ({bad[0]}, {bad[1]}) is outside the group: x, y >= 1")
    return pts


def _drop_outside(pts: np.ndarray, topo: Topology, role: str) -> np.ndarray:
    """Cell index of each point, -1 dropped with a warning (IQR drops them too)."""
    # The lower bounds are validated already, so on a rectangle this is IQR's x <= W, y <= H.
    idx = topo.index_of(pts[:, 0], pts[:, 1])
    outside = idx < 0
    if outside.any():
        bad = ", ".join(f"({x}, {y})" for x, y in pts[outside][:5])
        more = ", ..." if outside.sum() > 5 else ""
        what = "not sites of the group" if topo.is_sparse else "beyond the group"
        warnings.warn(
            f"{role}: dropped {int(outside.sum())} point(s) {what} "
            f"({topo.width}x{topo.height}): {bad}{more}",
            stacklevel=4,
        )
    return idx


def _resolve(sub: MappedSubPopulation, topo: Topology, role: str) -> _Cells:
    """Return the cells of a sub-population and the (width, height, offset) box of §4.2."""
    kind = sub.kind
    if kind == "all":
        xy = topo.coords()
        return _Cells(xy, topo.width, topo.height, 0, 0)
    if kind == "region":
        assert sub.region is not None
        xs, ys, w, h = _fix_region(sub.region, topo, role)
        if topo.points is None:
            # getPoints4Rect(int...): y outer, x inner, i.e. row-major.
            yy, xx = np.meshgrid(
                np.arange(ys, ys + h, dtype=np.int64),
                np.arange(xs, xs + w, dtype=np.int64),
                indexing="ij",
            )
            xy = np.column_stack([xx.ravel(), yy.ravel()])
        else:
            c = topo.coords()
            inside = (c[:, 0] >= xs) & (c[:, 0] < xs + w) & (c[:, 1] >= ys) & (c[:, 1] < ys + h)
            xy = c[inside]
        if len(xy) == 0:
            raise BuildError(f"{role} region [{xs}, {ys}, {w}, {h}] holds no cell of the group")
        return _Cells(xy, w, h, xs - 1, ys - 1)
    pts = _points_array(sub.points, role)  # type: ignore[attr-defined]
    idx = _drop_outside(pts, topo, role)
    idx = np.unique(idx[idx >= 0])  # the group's index order, repeats collapsed
    if len(idx) == 0:
        raise BuildError(f"{role} points: none of them is a cell of the group")
    xy = topo.coords()[idx]
    # PatternMapped never sees a list; these box values are not used.
    return _Cells(xy, topo.width, topo.height, 0, 0)


# =============================================================================================
# Patterns (IQR §4.2, §11.3)
# =============================================================================================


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

    @staticmethod
    def pairs(p: BaseParams, src: Topology, tgt: Topology) -> PatternPairs:
        """Return the (source point, target point) pairs, in IQR's order."""
        raise NotImplementedError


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
        source: MappedSubPopulation = _subpop_field()
        target: MappedSubPopulation = _subpop_field()

    @staticmethod
    def pairs(p: Params, src: Topology, tgt: Topology) -> PatternPairs:
        """Return the mapped pairs (see the class notes)."""
        s = _resolve(p.source, src, "source")
        t = _resolve(p.target, tgt, "target")
        if s.width * s.height > t.width * t.height:
            rx, ry = s.width / t.width, s.height / t.height
            x, y = _project(t.xy, rx, ry, s.xoff, s.yoff)
            if p.mode == "center":
                return PatternPairs(x, y, *(t.xy.T.astype(np.float64)))
            pair, cx, cy = rect_cells(x, y, float(np.rint(rx)), float(np.rint(ry)))
            pair, cx, cy = _keep_sites(src, pair, cx, cy)
            return _pairs(np.column_stack([cx, cy]), t.xy[pair])
        rx, ry = t.width / s.width, t.height / s.height
        x, y = _project(s.xy, rx, ry, t.xoff, t.yoff)
        if p.mode == "center":
            return PatternPairs(*(s.xy.T.astype(np.float64)), x, y)
        pair, cx, cy = rect_cells(x, y, float(np.rint(rx)), float(np.rint(ry)))
        pair, cx, cy = _keep_sites(tgt, pair, cx, cy)
        return _pairs(s.xy[pair], np.column_stack([cx, cy]))


def _project(xy: np.ndarray, rx: float, ry: float, xoff: int, yoff: int):
    # Same operation order as IQR, so the projection points are bit-identical.
    xp = (xy[:, 0] - xy[0, 0] + 1).astype(np.float64)
    yp = (xy[:, 1] - xy[0, 1] + 1).astype(np.float64)
    return ((xp - 0.5) * rx) + 0.5 + xoff, ((yp - 0.5) * ry) + 0.5 + yoff


def _keep_sites(topo: Topology, pair, x, y):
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

    class Params(BaseParams):
        """Parameters of ``foreach``."""

        source: SubPopulation = _subpop_field()
        target: SubPopulation = _subpop_field()

    @staticmethod
    def pairs(p: Params, src: Topology, tgt: Topology) -> PatternPairs:
        """Return the product of the two sub-populations."""
        return _product(_resolve(p.source, src, "source").xy, _resolve(p.target, tgt, "target").xy)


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

    class Params(BaseParams):
        """Parameters of ``tuples``."""

        tuples: Annotated[list[PointTuple], Field(min_length=1)]

    @staticmethod
    def pairs(p: Params, src: Topology, tgt: Topology) -> PatternPairs:
        """Return the concatenated products of the tuples."""
        parts = []
        for k, tup in enumerate(p.tuples):
            sp = _points_array(tup.source, f"tuple {k} source")
            tp = _points_array(tup.target, f"tuple {k} target")
            sp = sp[_drop_outside(sp, src, f"tuple {k} source") >= 0]
            tp = tp[_drop_outside(tp, tgt, f"tuple {k} target") >= 0]
            if len(sp) and len(tp):
                parts.append(_product(sp, tp))
        if not parts:
            raise BuildError("tuples: no tuple has points inside both groups")
        return PatternPairs(
            *(np.concatenate([getattr(q, a) for q in parts]) for a in ("sx", "sy", "tx", "ty"))
        )


@PATTERNS.register("one_to_one")
class PatternOneToOne(Pattern):
    """Cell i of the source paired with cell i of the target (not an IQR type).

    No parameters. The groups must have the same number of cells; their shapes may differ
    (cells are matched by index). With equal shapes it equals IQR's ``mapped`` ``center``.
    """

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


@PATTERNS.register("all_to_all")
class PatternAllToAll(Pattern):
    """Every source cell paired with every target cell: ``foreach`` with ``all`` × ``all``.

    No parameters. Pairs are source-major (all targets of source cell 0 first).
    """

    class Params(BaseParams):
        """``all_to_all`` takes no parameters."""

    @staticmethod
    def pairs(p: Params, src: Topology, tgt: Topology) -> PatternPairs:
        """Return the product of all cells."""
        return _product(src.coords(), tgt.coords())


# =============================================================================================
# Cell sets (IQR §4.3, ClsTopologyRect::getPoints4Rect / getPoints4Ellipse)
# =============================================================================================


def _ranges(lo: np.ndarray, hi: np.ndarray, pair: np.ndarray | None = None):
    """Expand integer ranges [lo, hi] into (owner, value), owner-major, ascending values."""
    n = np.maximum(hi - lo + 1, 0).astype(np.int64)
    owner = np.repeat(np.arange(len(n), dtype=np.int64), n)
    start = np.cumsum(n) - n
    k = np.arange(owner.size, dtype=np.int64) - start[owner]
    return owner, lo.astype(np.int64)[owner] + k


def rect_cells(cx, cy, width: float, height: float):
    """Integer cells of IQR's rectangle around each centre.

    Parameters
    ----------
    cx, cy : array_like of float, shape (P,)
        Centres (real lattice coordinates).
    width, height : float
        Rectangle size (the same for every centre).

    Returns
    -------
    pair, x, y : numpy.ndarray of int64
        For each centre in order, the cells x ∈ [⌈c_x - w/2⌉, ⌊c_x + w/2⌋] and
        y ∈ [⌈c_y - h/2⌉, ⌊c_y + h/2⌋], **x outermost** (IQR's loop order). Unbounded: the
        caller filters. 1×1 at an integer centre is 1 cell, at a half-integer centre 2 per
        axis; an even w at an integer centre spans w + 1 cells; w = 0 gives 1 cell at an
        integer centre and none otherwise.
    """
    cx = np.asarray(cx, dtype=np.float64)
    cy = np.asarray(cy, dtype=np.float64)
    # ``-w/2 + c`` as IQR writes it (identical in IEEE arithmetic to ``c - w/2``).
    xlo, xhi = np.ceil(-width / 2.0 + cx), np.floor(width / 2.0 + cx)
    ylo, yhi = np.ceil(-height / 2.0 + cy), np.floor(height / 2.0 + cy)
    col, x = _ranges(xlo, xhi)
    pair, y = _ranges(ylo[col], yhi[col])
    return col[pair], x[pair], y


def ellipse_cells(cx, cy, width: float, height: float):
    """Integer cells of IQR's ellipse around each centre.

    Parameters
    ----------
    cx, cy : array_like of float, shape (P,)
        Centres.
    width, height : float
        Ellipse size, a = w/2, b = h/2.

    Returns
    -------
    pair, x, y : numpy.ndarray of int64
        For each integer x of the rectangle's x-range [x_lo, x_hi], with
        ξ = x - x_lo - (x_hi - x_lo)/2 (the offset from the middle of the *integer* range,
        not from c_x) and η = √(b² - ξ²·b²/a²), the cells y ∈ [⌈c_y - η⌉, ⌊c_y + η⌋];
        x outermost. 3×3 gives 9 cells, 5×5 21, 2×2 at an integer centre a cross of 5;
        w = 0 gives no cells (IQR computes 0/0 = NaN there).
    """
    cx = np.asarray(cx, dtype=np.float64)
    cy = np.asarray(cy, dtype=np.float64)
    xlo, xhi = np.ceil(-width / 2.0 + cx), np.floor(width / 2.0 + cx)
    col, x = _ranges(xlo, xhi)
    eta = _eta(x.astype(np.float64), xlo[col], xhi[col], width, height)
    valid = ~np.isnan(eta)
    cyc = cy[col]
    ylo = np.where(valid, np.ceil(-eta + cyc), 0.0)
    yhi = np.where(valid, np.floor(eta + cyc), -1.0)
    pair, y = _ranges(ylo, yhi)
    return col[pair], x[pair], y


def _eta(x, xlo, xhi, width: float, height: float) -> np.ndarray:
    """IQR's half-height of the ellipse column at x, NaN where IQR gets NaN."""
    a, b = width / 2.0, height / 2.0
    xi = x - xlo - (xhi - xlo) / 2.0
    with np.errstate(invalid="ignore", divide="ignore"):
        # pow(fb,2) - (pow(fxx,2)*pow(fb,2)) / pow(fa,2), in IQR's operation order.
        return np.sqrt(b * b - (xi * xi) * (b * b) / (a * a))


def _in_rect(pair, x, y, cx, cy, width: float, height: float) -> np.ndarray:
    """Whether each cell lies in the rectangle of its pair (for window differences)."""
    c_x, c_y = cx[pair], cy[pair]
    return (
        (x >= np.ceil(-width / 2.0 + c_x))
        & (x <= np.floor(width / 2.0 + c_x))
        & (y >= np.ceil(-height / 2.0 + c_y))
        & (y <= np.floor(height / 2.0 + c_y))
    )


def _in_ellipse(pair, x, y, cx, cy, width: float, height: float) -> np.ndarray:
    """Whether each cell lies in the ellipse of its pair (NaN columns hold none)."""
    c_x, c_y = cx[pair], cy[pair]
    xlo, xhi = np.ceil(-width / 2.0 + c_x), np.floor(width / 2.0 + c_x)
    eta = _eta(x.astype(np.float64), xlo, xhi, width, height)
    with np.errstate(invalid="ignore"):
        # Comparisons with NaN are False, which is IQR's empty column.
        return (x >= xlo) & (x <= xhi) & (y >= np.ceil(-eta + c_y)) & (y <= np.floor(eta + c_y))


# =============================================================================================
# Arborizations (IQR §4.3, §11.4)
# =============================================================================================


def _window(p, cx, cy, cells, inside):
    """Cells of the outer shape minus those inside the inner one (IQR's window arborizations)."""
    cx = np.asarray(cx, dtype=np.float64)
    cy = np.asarray(cy, dtype=np.float64)
    pair, x, y = cells(cx, cy, float(p.outer_width), float(p.outer_height))
    out = ~inside(pair, x, y, cx, cy, float(p.inner_width), float(p.inner_height))
    return pair[out], x[out], y[out]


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

    @staticmethod
    def cells(p: ArborizationParams, cx, cy, topo: Topology, rng: np.random.Generator):
        """Return ``(pair, x, y)`` int64 candidate cells (unwrapped, unfiltered), pair-major."""
        raise NotImplementedError


@ARBORIZATIONS.register("rect")
class ArbRect(Arborization):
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
    2×2 at an integer centre is 3×3. See :func:`rect_cells`.
    """

    class Params(ArborizationParams):
        """Parameters of ``rect``."""

        width: int = Field(1, ge=1)
        height: int = Field(1, ge=1)

    @staticmethod
    def cells(p: Params, cx, cy, topo: Topology, rng: np.random.Generator):
        """Return the rectangle's cells around each centre."""
        return rect_cells(cx, cy, float(p.width), float(p.height))


@ARBORIZATIONS.register("ellipse")
class ArbEllipse(Arborization):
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
    cells, 5×5 gives 21. See :func:`ellipse_cells`.
    """

    class Params(ArborizationParams):
        """Parameters of ``ellipse``."""

        width: int = Field(1, ge=1)
        height: int = Field(1, ge=1)

    @staticmethod
    def cells(p: Params, cx, cy, topo: Topology, rng: np.random.Generator):
        """Return the ellipse's cells around each centre."""
        return ellipse_cells(cx, cy, float(p.width), float(p.height))


class _WindowParams(ArborizationParams):
    inner_width: int = Field(0, ge=0)
    inner_height: int = Field(0, ge=0)
    outer_width: int = Field(1, ge=1)
    outer_height: int = Field(1, ge=1)


@ARBORIZATIONS.register("rect_window")
class ArbRectWindow(Arborization):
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

    class Params(_WindowParams):
        """Parameters of ``rect_window``."""

    @staticmethod
    def cells(p: Params, cx, cy, topo: Topology, rng: np.random.Generator):
        """Return the window's cells around each centre."""
        return _window(p, cx, cy, rect_cells, _in_rect)


@ARBORIZATIONS.register("ellipse_window")
class ArbEllipseWindow(Arborization):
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

    class Params(_WindowParams):
        """Parameters of ``ellipse_window``."""

    @staticmethod
    def cells(p: Params, cx, cy, topo: Topology, rng: np.random.Generator):
        """Return the window's cells around each centre."""
        return _window(p, cx, cy, ellipse_cells, _in_ellipse)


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

    @staticmethod
    def cells(p: Params, cx, cy, topo: Topology, rng: np.random.Generator):
        """Return ``count`` distinct random cells for each centre."""
        pair, idx = _distinct_draws(len(np.atleast_1d(cx)), p.count, topo.size, rng)
        xy = topo.coords()[idx]
        return pair, xy[:, 0], xy[:, 1]


#: largest pairs × cells product for which ArbRandom tracks draws in a dense table
_DENSE_SEEN_LIMIT = 50_000_000


def _distinct_draws(n_pairs: int, count: int, n_cells: int, rng: np.random.Generator):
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

    @staticmethod
    def cells(p: Params, cx, cy, topo: Topology, rng: np.random.Generator):
        """Return all cells for each centre."""
        n_pairs = len(np.atleast_1d(cx))
        xy = topo.coords()
        pair = np.repeat(np.arange(n_pairs, dtype=np.int64), len(xy))
        return pair, np.tile(xy[:, 0], n_pairs), np.tile(xy[:, 1], n_pairs)


# =============================================================================================
# Expansion
# =============================================================================================


@dataclass
class Synapses:
    """The synapses of one connection, in IQR's order.

    Attributes
    ----------
    pre : numpy.ndarray
        int64 (n,) source cell index.
    post : numpy.ndarray
        int64 (n,) target cell index.
    dist : numpy.ndarray
        float64 (n,) distance from the arborized cell to the real projection point,
        on unwrapped coordinates (IQR §4.3); the input of the delay and attenuation functions.
    """

    pre: np.ndarray
    post: np.ndarray
    dist: np.ndarray

    def __len__(self) -> int:
        return len(self.pre)


def _coerce(cls: type, params: Any, what: str) -> Any:
    """Accept a validated Params, a mapping or None (defaults) for ``cls``."""
    model = cls.Params
    if isinstance(params, model):
        return params
    data = {} if params is None else params
    if isinstance(data, BaseModel):
        data = data.model_dump()
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        msgs = "; ".join(
            f"{'.'.join(str(x) for x in e['loc']) or '(top)'}: {e['msg']}" for e in exc.errors()
        )
        raise BuildError(f"{what} '{getattr(cls, 'type_name', cls.__name__)}': {msgs}") from None


def expand(
    pattern_cls: type[Pattern],
    pattern_params: Any,
    arb_cls: type[Arborization],
    arb_params: Any,
    src: Topology,
    tgt: Topology,
    rng: np.random.Generator,
) -> Synapses:
    """Expand one connection into synapses, as IQR's ``calculateArbPattern``.

    Parameters
    ----------
    pattern_cls, arb_cls : type
        Registered pattern and arborization types (``PATTERNS.get(...)``).
    pattern_params, arb_params : Params, mapping or None
        Their parameters (validated models; a mapping is validated here; None = defaults).
    src, tgt : Topology
        Source and target group topologies (may be the same object).
    rng : numpy.random.Generator
        Stream for ``ArbRandom`` and ``initialization_probability`` (see the module notes
        for the draw order).

    Returns
    -------
    Synapses
        Pattern pair order, then arborization cell order within a pair.

    Raises
    ------
    BuildError
        For the cases IQR cannot handle (see the module docstring).
    """
    pp = _coerce(pattern_cls, pattern_params, "pattern")
    ap = _coerce(arb_cls, arb_params, "arborization")
    pairs = pattern_cls.pairs(pp, src, tgt)
    if ap.direction == "PF":
        home, cx, cy = tgt, pairs.tx, pairs.ty
        fixed = src.index_of(np.rint(pairs.sx), np.rint(pairs.sy))
    else:
        home, cx, cy = src, pairs.sx, pairs.sy
        fixed = tgt.index_of(np.rint(pairs.tx), np.rint(pairs.ty))
    ok = fixed >= 0
    if not ok.all():
        # Only on sparse groups: a rounded projection point that is not a site (IQR would
        # index past its cell list). The pair has no cell to connect, so it is dropped.
        cx, cy, fixed = cx[ok], cy[ok], fixed[ok]
    pair, x, y = arb_cls.cells(ap, cx, cy, home, rng)
    cell, dist, pair = _place(home, pair, x, y, cx, cy, ap.initialization_probability, rng)
    other = fixed[pair]
    if ap.direction == "PF":
        return Synapses(pre=other, post=cell, dist=dist)
    return Synapses(pre=cell, post=other, dist=dist)


def _place(topo: Topology, pair, x, y, cx, cy, prob: float, rng: np.random.Generator):
    """Probability test, distance, wrap and bounds: IQR's ``getCellsForArborization``."""
    idx = None
    if topo.points is not None:
        # Sparse: the cell sets are intersected with the sites before the probability draws.
        idx = topo.index_of(x, y)
        keep = idx >= 0
        if not keep.all():
            pair, x, y, idx = pair[keep], x[keep], y[keep], idx[keep]
    if prob < 1.0:
        # IQR: r = lrint(100·U), keep if r <= 100·p (p = 0 keeps r = 0, about 0.5 %).
        keep = np.rint(rng.random(pair.size) * 100.0) <= prob * 100.0
        pair, x, y = pair[keep], x[keep], y[keep]
        if idx is not None:
            idx = idx[keep]
    dx = cx[pair] - x
    dy = cy[pair] - y
    dist = np.sqrt(dx * dx + dy * dy)
    if idx is not None:
        return idx, dist, pair
    w, h = topo.width, topo.height
    if topo.wrap_x:
        # A single wrap, as IQR: cells more than one width away stay outside.
        x = np.where(x <= w, x, x - w)
        x = np.where(x > 0, x, w + x)
    if topo.wrap_y:
        y = np.where(y <= h, y, y - h)
        y = np.where(y > 0, y, h + y)
    inside = (x >= 1) & (x <= w) & (y >= 1) & (y <= h)
    if not inside.all():
        pair, x, y, dist = pair[inside], x[inside], y[inside], dist[inside]
    return (y - 1) * w + x - 1, dist, pair
