"""Sub-populations (docs/iqr.md §4.1): the cells one side of a pattern selects.

The YAML forms (``all``, ``{region: ...}``, ``{points: ...}``) as parameter models, and
:func:`resolve`, which turns one into the group's cells plus the box IQR's mapping uses.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PositiveInt, model_serializer, model_validator
from pydantic_core.core_schema import SerializerFunctionWrapHandler

from ...errors import BuildError
from ..base import Params as BaseParams
from ..topology import Topology

__all__ = ["Cells", "MappedSubPopulation", "PointList", "SubPopulation", "box", "count_cells",
           "drop_outside", "points_array", "resolve", "subpop_field"]

# Lists, not tuples: the spec layer validates YAML in strict mode, which accepts only lists.
#: 1-based lattice point ``[x, y]``
Point = Annotated[list[PositiveInt], Field(min_length=2, max_length=2)]
#: ``[xstart, ystart, width, height]``, 1-based start
RegionBox = Annotated[list[PositiveInt], Field(min_length=4, max_length=4)]
PointList = Annotated[list[Point], Field(min_length=1)]

_SUBPOP_FORMS = "'all', {region: [xstart, ystart, width, height]} or {points: [[x, y], ...]}"
_MAPPED_FORMS = "'all' or {region: [xstart, ystart, width, height]}"


def _schema_with_all(schema: dict[str, Any]) -> None:
    # The bare string ``all`` is handled by a before-validator, so add it to the JSON schema.
    obj = dict(schema)
    schema.clear()
    schema.update({"title": obj.get("title"), "anyOf": [{"const": "all"}, obj]})


class MappedSubPopulation(BaseParams):
    """A sub-population as ``PatternMapped`` accepts it: ``all`` or a region.

    YAML forms: ``all`` (IQR ``<All/>``) or ``{region: [xstart, ystart, width, height]}``
    (IQR ``<Region>``, 1-based start, all four >= 1).

    Semantics (docs/iqr.md §4.1, ``checkNfixPatternBoundaries``): a region overhanging the right or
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
    def _to_yaml(self, handler: SerializerFunctionWrapHandler) -> Any:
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


def subpop_field() -> Any:
    """Return a sub-population field defaulting to ``all``.

    ``validate_default`` turns the default string into the model.
    """
    return Field(default="all", validate_default=True)


@dataclass(frozen=True)
class Cells:
    """A resolved sub-population: its cells and the box IQR's mapping uses."""

    xy: np.ndarray  # (n, 2) int64 cells in list order
    width: int
    height: int
    xoff: int
    yoff: int


def _fix_region(box: Sequence[int], topo: Topology, role: str) -> tuple[int, int, int, int]:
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


def points_array(points: Sequence[Sequence[int]], role: str) -> np.ndarray:
    """Return the points as an (n, 2) int64 array; a coordinate below 1 is a BuildError."""
    pts = np.asarray(points, dtype=np.int64).reshape(-1, 2)
    if (pts < 1).any():
        bad = pts[(pts < 1).any(axis=1)][0]
        raise BuildError(f"{role} point ({bad[0]}, {bad[1]}) is outside the group: x, y >= 1")
    return pts


def drop_outside(pts: np.ndarray, topo: Topology, role: str) -> np.ndarray:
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


def resolve(sub: MappedSubPopulation, topo: Topology, role: str) -> Cells:
    """Return the cells of a sub-population and the (width, height, offset) box of §4.2."""
    kind = sub.kind
    if kind == "all":
        xy = topo.coords()
        return Cells(xy, topo.width, topo.height, 0, 0)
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
        return Cells(xy, w, h, xs - 1, ys - 1)
    pts = points_array(sub.points, role)  # type: ignore[attr-defined]
    idx = drop_outside(pts, topo, role)
    idx = np.unique(idx[idx >= 0])  # the group's index order, repeats collapsed
    if len(idx) == 0:
        raise BuildError(f"{role} points: none of them is a cell of the group")
    xy = topo.coords()[idx]
    # PatternMapped never sees a list; these box values are not used.
    return Cells(xy, topo.width, topo.height, 0, 0)


def box(sub: MappedSubPopulation, topo: Topology, role: str) -> tuple[int, int]:
    """Return the (width, height) of the box :func:`resolve` gives, without listing cells."""
    if sub.region is None:
        return topo.width, topo.height
    _, _, w, h = _fix_region(sub.region, topo, role)
    return w, h


def count_cells(sub: MappedSubPopulation, topo: Topology, role: str) -> int:
    """Return the number of cells :func:`resolve` gives, in closed form on a rectangle.

    Builds nothing the size of the group (its size is untrusted): a sparse group and a point
    list are resolved, both as large as the lists the file holds.
    """
    if topo.points is not None:
        return len(resolve(sub, topo, role).xy)
    points = getattr(sub, "points", None)
    if points is not None:
        pts = points_array(points, role)
        pts = pts[(pts[:, 0] <= topo.width) & (pts[:, 1] <= topo.height)]
        return len(np.unique(pts, axis=0))
    w, h = box(sub, topo, role)
    return w * h
