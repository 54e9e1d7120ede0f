"""The resolved :class:`Layout`: an arena as plain numbers, ready to build a world from."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Layout:
    """A resolved arena: plain numbers, ready to build a world from.

    Attributes
    ----------
    width, height : float
        Interior ``[0, width] x [0, height]``.
    nest, feeder : numpy.ndarray
        ``(2,)`` centres, with ``nest_radius`` and ``feeder_radius``.
    names : list of str
        Landmark identities, in a fixed order (the row order of every landmark array).
    positions : numpy.ndarray
        ``(L, 2)`` layout (original) centres.
    radii : numpy.ndarray
        ``(L,)`` radii.
    hues : numpy.ndarray
        ``(L,)`` hues in radians, in [0, 2 pi).
    obstacles : list of numpy.ndarray
        Convex ``(V, 2)`` polygons.
    """

    width: float
    height: float
    nest: np.ndarray
    nest_radius: float
    feeder: np.ndarray
    feeder_radius: float
    names: list[str]
    positions: np.ndarray
    radii: np.ndarray
    hues: np.ndarray
    obstacles: list[np.ndarray] = field(default_factory=list)
