"""Resolving layout parameters into a :class:`Layout`: explicit ones as written, A and C drawn."""

from __future__ import annotations

import math

import numpy as np

from .arena_a import arena_a
from .arena_c import arena_c
from .hues import default_hues
from .params import ArenaALayout, ArenaCLayout, ExplicitLayout
from .resolved import Layout


def build_layout(p: ExplicitLayout | ArenaALayout | ArenaCLayout,
                 rng: np.random.Generator) -> Layout:
    """Resolve layout parameters into a :class:`Layout`, drawing placements from ``rng``."""
    if isinstance(p, ExplicitLayout):
        return explicit_layout(p)
    if isinstance(p, ArenaALayout):
        return arena_a(p, rng)
    return arena_c(p, rng)


def explicit_layout(p: ExplicitLayout) -> Layout:
    """Return the layout exactly as written."""
    n = len(p.landmarks)
    default = default_hues(n)
    hues = np.array([default[j] if lm.hue_deg is None else math.radians(lm.hue_deg)
                     for j, lm in enumerate(p.landmarks)])
    return Layout(
        width=p.width, height=p.height,
        nest=np.array(p.nest, dtype=float), nest_radius=p.nest_radius,
        feeder=np.array(p.feeder, dtype=float), feeder_radius=p.feeder_radius,
        names=[lm.name for lm in p.landmarks],
        positions=np.array([lm.position for lm in p.landmarks], dtype=float).reshape(n, 2),
        radii=np.full(n, p.landmark_radius),
        hues=np.mod(hues, 2.0 * np.pi),
        obstacles=[np.array(poly, dtype=float) for poly in p.obstacles],
    )
