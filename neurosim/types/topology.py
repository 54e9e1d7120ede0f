"""Group topologies: which lattice sites hold cells, and the cell index of each site.

IQR (``docs/iqr.md`` §1.3, §4.5, §11.6) knows two usable topologies:

* ``TopologyRect``: a full W×H lattice, 1-based (x, y) with (1, 1) at the top left, cells
  indexed row-major, ``idx = (y - 1)·W + x - 1``; optionally a cylinder (``cylinderVert``
  joins the left and right edges, i.e. wraps **x**; ``cylinderHor`` wraps **y**).
* ``TopologySparse``: only listed sites hold cells; a cell's index is its rank in the site
  list sorted by ``(y - 1)·W' + x - 1`` with ``W' = x_max - x_min + 1``.

Both are one :class:`Topology` value here; the connectivity code only needs its coordinates and
a vectorised coordinate → index lookup.
"""

from __future__ import annotations

import operator
import warnings
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from ..errors import BuildError

__all__ = ["MAX_SITE", "Topology"]

#: Largest coordinate of a sparse site (IQR's 32-bit int)
MAX_SITE = 2**31 - 1


@dataclass(frozen=True, eq=False)
class Topology:
    """The lattice of one group.

    Parameters
    ----------
    width, height : int
        Lattice size (IQR ``hcount`` / ``vcount``). For a sparse topology these are the extents
        of the sites, ``x_max - x_min + 1`` and ``y_max - y_min + 1``, as IQR reports them and
        uses them (e.g. for the ratios of ``PatternMapped``).
    wrap_x : bool
        IQR ``cylinderVert``: the left and right edges are joined (arborizations wrap in x).
    wrap_y : bool
        IQR ``cylinderHor``: the top and bottom edges are joined.
    points : numpy.ndarray or None
        ``None`` for a full rectangle. For a sparse topology, the (n, 2) int64 1-based (x, y)
        sites in IQR's index order; build it with :meth:`sparse`, which applies IQR's rules.

    Notes
    -----
    Instances are immutable and hashable (the site array is stored read-only), so a builder
    can use them as cache keys. Wrapping applies only to rectangles, as in IQR.
    """

    width: int
    height: int
    wrap_x: bool = False
    wrap_y: bool = False
    points: np.ndarray | None = None

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            try:
                value = operator.index(getattr(self, name))
            except TypeError:
                raise BuildError(
                    f"topology {name} must be an integer (got {getattr(self, name)!r})"
                ) from None
            if value < 1:
                raise BuildError(f"topology {name} must be >= 1 (got {value})")
            object.__setattr__(self, name, int(value))
        object.__setattr__(self, "wrap_x", bool(self.wrap_x))
        object.__setattr__(self, "wrap_y", bool(self.wrap_y))
        if self.points is None:
            return
        if self.wrap_x or self.wrap_y:
            raise BuildError("a sparse topology cannot wrap (IQR wraps rectangles only)")
        pts = _as_points(self.points)
        if len(pts) == 0:
            raise BuildError("a sparse topology needs at least one site")
        canonical = _canonical_sites(pts)
        # A directly constructed sparse topology must already be in IQR's canonical form;
        # silently re-sorting would change what index a caller thinks a site has.
        if (
            len(canonical) != len(pts)
            or not np.array_equal(canonical, pts)
            or self.width != int(pts[:, 0].max() - pts[:, 0].min() + 1)
            or self.height != int(pts[:, 1].max() - pts[:, 1].min() + 1)
        ):
            raise BuildError(
                "sparse sites must be unique, positive, sorted row-major and match width/height; "
                "build them with Topology.sparse(points)"
            )
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)

    # -- construction ------------------------------------------------------------------------

    @classmethod
    def rect(cls, width: int, height: int, wrap_x: bool = False, wrap_y: bool = False) -> Topology:
        """Make a full ``width`` × ``height`` lattice (IQR ``TopologyRect``)."""
        return cls(width, height, wrap_x, wrap_y)

    @classmethod
    def sparse(cls, points: ArrayLike) -> Topology:
        """Make a topology holding cells only at ``points`` (IQR ``TopologySparse``).

        Parameters
        ----------
        points : array_like of int, shape (n, 2)
            1-based (x, y) sites, in any order.

        Returns
        -------
        Topology
            Sites with x ≤ 0 or y ≤ 0 dropped (as IQR's parser does; a warning names them),
            the rest sorted by IQR's key ``(y - 1)·W' + x - 1``, ``W' = x_max - x_min + 1``,
            which is row-major order; width and height are the extents of the sites.

        Raises
        ------
        BuildError
            If no site is left or a site is listed twice (IQR would keep both, but the second
            cell could never be addressed: every lookup finds the first).
        """
        pts = _as_points(points)
        keep = (pts[:, 0] > 0) & (pts[:, 1] > 0)
        if not keep.all():
            dropped = ", ".join(f"({x}, {y})" for x, y in pts[~keep][:5])
            warnings.warn(
                f"sparse topology: dropped {int((~keep).sum())} site(s) with x <= 0 or y <= 0: "
                f"{dropped}{', ...' if (~keep).sum() > 5 else ''}",
                stacklevel=2,
            )
            pts = pts[keep]
        if len(pts) == 0:
            raise BuildError("a sparse topology needs at least one site with x >= 1 and y >= 1")
        canonical = _canonical_sites(pts)
        if len(canonical) != len(pts):
            key = _site_keys(pts)
            uniq, counts = np.unique(key, return_counts=True)
            dup = pts[np.flatnonzero(key == uniq[counts > 1][0])[0]]
            raise BuildError(f"sparse topology: site ({dup[0]}, {dup[1]}) is listed twice")
        width = int(canonical[:, 0].max() - canonical[:, 0].min() + 1)
        height = int(canonical[:, 1].max() - canonical[:, 1].min() + 1)
        return cls(width, height, points=canonical)

    # -- queries -----------------------------------------------------------------------------

    @property
    def is_sparse(self) -> bool:
        """Whether only listed sites hold cells."""
        return self.points is not None

    @property
    def size(self) -> int:
        """The number of cells."""
        if self.points is None:
            return self.width * self.height
        return len(self.points)

    def coords(self) -> np.ndarray:
        """Return the (size, 2) int64 1-based (x, y) of every cell, in index order.

        Row-major (y outer, x inner) for a rectangle; the site order for a sparse topology.
        The array is shared and read-only.
        """
        return self._coords

    def index_of(self, x: ArrayLike, y: ArrayLike) -> np.ndarray:
        """Return the int64 cell index at each (x, y), or -1 where there is no cell.

        Parameters
        ----------
        x, y : array_like
            1-based lattice coordinates (broadcast together). Non-integral values hold no cell.

        Returns
        -------
        numpy.ndarray
            Same shape as the broadcast inputs (0-d for scalars). No wrapping is applied:
            wrapping belongs to the arborization step (docs/iqr.md §4.3).
        """
        xa, ya = np.broadcast_arrays(np.asarray(x), np.asarray(y))
        valid = np.ones(xa.shape, dtype=bool)
        if xa.dtype.kind not in "iub" or ya.dtype.kind not in "iub":
            xf = xa.astype(np.float64)
            yf = ya.astype(np.float64)
            # NaN compares False here too, so it maps to "no cell".
            valid = (xf == np.floor(xf)) & (yf == np.floor(yf))
            xa = np.where(valid, xf, 0).astype(np.int64)
            ya = np.where(valid, yf, 0).astype(np.int64)
        else:
            xa = xa.astype(np.int64)
            ya = ya.astype(np.int64)
        out = np.full(xa.shape, -1, dtype=np.int64)
        if self.points is None:
            valid &= (xa >= 1) & (xa <= self.width) & (ya >= 1) & (ya <= self.height)
            out[valid] = (ya[valid] - 1) * self.width + xa[valid] - 1
            return out
        x0, y0 = self._origin
        valid &= (xa >= x0) & (xa < x0 + self.width) & (ya >= y0) & (ya < y0 + self.height)
        key = (ya[valid] - y0) * self.width + (xa[valid] - x0)
        keys = self._box_keys
        pos = np.searchsorted(keys, key)
        pos_c = np.minimum(pos, len(keys) - 1)
        found = keys[pos_c] == key
        res = np.where(found, pos_c, -1)
        out[valid] = res
        return out

    # -- internals ---------------------------------------------------------------------------

    @cached_property
    def _coords(self) -> np.ndarray:
        if self.points is not None:
            return self.points
        idx = np.arange(self.size, dtype=np.int64)
        c = np.empty((self.size, 2), dtype=np.int64)
        c[:, 0] = idx % self.width + 1
        c[:, 1] = idx // self.width + 1
        c.setflags(write=False)
        return c

    @cached_property
    def _origin(self) -> tuple[int, int]:
        assert self.points is not None
        return int(self.points[:, 0].min()), int(self.points[:, 1].min())

    @cached_property
    def _box_keys(self) -> np.ndarray:
        # Row-major keys within the bounding box: strictly increasing because the sites are
        # sorted row-major and unique, so a binary search finds a site's index.
        x0, y0 = self._origin
        assert self.points is not None
        return (self.points[:, 1] - y0) * self.width + (self.points[:, 0] - x0)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Topology):
            return NotImplemented
        same = (self.width, self.height, self.wrap_x, self.wrap_y) == (
            other.width,
            other.height,
            other.wrap_x,
            other.wrap_y,
        )
        if not same:
            return False
        if self.points is None or other.points is None:
            return self.points is None and other.points is None
        return np.array_equal(self.points, other.points)

    def __hash__(self) -> int:
        pts = None if self.points is None else self.points.tobytes()
        return hash((self.width, self.height, self.wrap_x, self.wrap_y, pts))

    def __repr__(self) -> str:
        if self.points is None:
            wrap = "".join(
                [", wrap_x=True" if self.wrap_x else "", ", wrap_y=True" if self.wrap_y else ""]
            )
            return f"Topology.rect({self.width}, {self.height}{wrap})"
        return f"Topology.sparse({self.points.tolist()!r})"


def _as_points(points: ArrayLike) -> np.ndarray:
    arr = np.asarray(points)
    if arr.size == 0:
        arr = arr.reshape(0, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise BuildError(f"sparse sites must be a list of [x, y] pairs (got shape {arr.shape})")
    if arr.dtype.kind == "f":
        if not np.all(np.isfinite(arr)) or not np.all(arr == np.floor(arr)):
            raise BuildError("sparse site coordinates must be integers")
    elif arr.dtype.kind not in "iu":
        raise BuildError("sparse site coordinates must be integers")
    if arr.size and arr.max() > MAX_SITE:  # the sort keys, extent x extent, must fit int64
        raise BuildError(f"sparse site coordinates must be at most {MAX_SITE:,} (IQR's int)")
    return np.array(arr, dtype=np.int64)


def _site_keys(pts: np.ndarray) -> np.ndarray:
    """IQR's sort key ``(y - 1)·W' + x - 1`` with ``W'`` the x extent (pointCompareSparse)."""
    w = pts[:, 0].max() - pts[:, 0].min() + 1
    return (pts[:, 1] - 1) * w + pts[:, 0] - 1


def _canonical_sites(pts: np.ndarray) -> np.ndarray:
    """Positive sites sorted by IQR's key, duplicates removed (callers compare lengths)."""
    if len(pts) == 0 or (pts <= 0).any():
        return pts[:0]
    key = _site_keys(pts)
    order = np.argsort(key, kind="stable")
    key = key[order]
    first = np.ones(len(key), dtype=bool)
    first[1:] = key[1:] != key[:-1]
    return pts[order][first]
