"""Expansion: one connection's pattern and arborization put together into synapses.

:func:`expand` runs the two stages of the package docstring and then IQR's
``getCellsForArborization`` (probability test, distance, wrap and bounds) in :func:`_place`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..base import coerce_params
from ..topology import Topology
from .arborizations import Arborization
from .patterns import Pattern

__all__ = ["Synapses", "expand"]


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
        on unwrapped coordinates (iqr.md §4.3); the input of the delay and attenuation functions.
    """

    pre: np.ndarray
    post: np.ndarray
    dist: np.ndarray

    def __len__(self) -> int:
        return len(self.pre)


def _coerce(cls: type[Pattern] | type[Arborization], params: Any, what: str) -> Any:
    """Accept a validated Params, a mapping or None (defaults) for ``cls``."""
    return coerce_params(cls.Params, params, f"{what} '{getattr(cls, 'type_name', cls.__name__)}'")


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


def _place(
    topo: Topology,
    pair: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    cx: np.ndarray,
    cy: np.ndarray,
    prob: float,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
