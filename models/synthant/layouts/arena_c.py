"""Arena C (model.md §4.3, §10.2): a corridor with wall blocks, a middle pair and end groups."""

from __future__ import annotations

import numpy as np

from .geometry import point_polygon_distance
from .hues import resolve_hues
from .params import ArenaCLayout, layout_names
from .placement import place_all, spaced
from .resolved import Layout


def arena_c_obstacles(p: ArenaCLayout) -> tuple[list[np.ndarray], list[str]]:
    """Return the wall-attached blocks of arena C and the wall (lower/upper) of each."""
    w, depth = p.obstacle_size
    polys: list[np.ndarray] = []
    sides: list[str] = []
    side = p.first_obstacle_side
    for x in p.obstacle_x:
        y0, y1 = (0.0, depth) if side == "lower" else (p.height - depth, p.height)
        polys.append(np.array([[x - w / 2, y0], [x + w / 2, y0], [x + w / 2, y1], [x - w / 2, y1]]))
        sides.append(side)
        side = "upper" if side == "lower" else "lower"
    return polys, sides


def arena_c(p: ArenaCLayout, rng: np.random.Generator) -> Layout:
    """Arena C: wall-attached blocks, a fixed middle pair and random end groups (§4.3, §10.2)."""
    nest = np.array(p.nest, dtype=float)
    feeder = np.array(p.feeder, dtype=float)
    R = p.landmark_radius
    obstacles, sides = arena_c_obstacles(p)
    route = feeder - nest
    u = route / np.linalg.norm(route)
    n_hat = np.array([-u[1], u[0]])
    if n_hat[1] < 0:
        n_hat = -n_hat  # +n_hat points to the upper wall

    def line_point(x):
        # the point of the nest-feeder line at abscissa x (the line is not vertical in arena C)
        s = (x - nest[0]) / u[0] if abs(u[0]) > 1e-12 else 0.0
        return nest + s * u

    mid = {}
    if p.middle_names:
        side = p.middle_side
        if side == "auto" and obstacles:
            xm = float(np.mean(p.middle_x))
            k = int(np.argmin([abs(x - xm) for x in p.obstacle_x]))
            side = "lower" if sides[k] == "upper" else "upper"
        sign = 1.0 if side == "upper" else -1.0
        for name, x in zip(p.middle_names, p.middle_x, strict=True):
            mid[name] = line_point(x) + sign * p.middle_offset * n_hat

    placed: list[np.ndarray] = list(mid.values())
    lo = R + p.wall_clearance
    positions: dict[str, np.ndarray] = dict(mid)
    for g in p.groups:
        x0, x1 = g.x_range

        def sample(x0=x0, x1=x1):
            x = rng.uniform(x0, x1)
            return line_point(x) + rng.uniform(-p.band, p.band) * n_hat

        def ok(q, placed):
            off = abs(float((q - nest) @ n_hat))
            if off < p.line_clearance or off > p.band:
                return False
            if any(point_polygon_distance(q, o) - R < p.obstacle_clearance for o in obstacles):
                return False
            return spaced(q, placed, p, lo, nest, feeder)

        group = place_all(g.names, sample, ok, placed, p.max_tries)
        placed += group
        positions.update(zip(g.names, group, strict=True))
    names = layout_names(p)
    n = len(names)
    return Layout(
        width=p.width, height=p.height, nest=nest, nest_radius=p.nest_radius,
        feeder=feeder, feeder_radius=p.feeder_radius, names=names,
        positions=np.array([positions[k] for k in names], dtype=float).reshape(n, 2),
        radii=np.full(n, R), hues=resolve_hues(p.hues_deg, n, p.hue_channel_deg),
        obstacles=obstacles,
    )
