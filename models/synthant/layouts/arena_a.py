"""Arena A (docs/model.md §4.1, §10.2): landmarks drawn alongside the nest -> feeder route."""

from __future__ import annotations

import math

import numpy as np

from .hues import resolve_hues
from .params import ArenaALayout
from .placement import place_all, spaced
from .resolved import Layout


def arena_a(p: ArenaALayout, rng: np.random.Generator) -> Layout:
    """Arena A: landmarks alongside the nest -> feeder route (docs/model.md §4.1 + §10.2)."""
    nest = np.array(p.nest, dtype=float)
    a = math.radians(p.feeder_angle_deg)
    u = np.array([math.cos(a), math.sin(a)])
    n_hat = np.array([-u[1], u[0]])
    feeder = nest + p.feeder_distance * u
    R = p.landmark_radius
    lo = R + p.wall_clearance

    def sample():
        return nest + rng.uniform(0.0, p.feeder_distance) * u + rng.uniform(-p.band, p.band) * n_hat

    def ok(q, placed):
        return spaced(q, placed, p, lo, nest, feeder)

    placed = place_all(p.names, sample, ok, [], p.max_tries)
    n = len(p.names)
    return Layout(
        width=p.width, height=p.height, nest=nest, nest_radius=p.nest_radius,
        feeder=feeder, feeder_radius=p.feeder_radius, names=list(p.names),
        positions=np.array(placed, dtype=float).reshape(n, 2), radii=np.full(n, R),
        hues=resolve_hues(p.hues_deg, n, p.hue_channel_deg), obstacles=[],
    )
