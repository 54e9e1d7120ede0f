"""Rejection sampling of landmark centres, shared by arenas A and C and by ``displace``."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .geometry import Point, distance, inside
from .params import ArenaALayout, ArenaCLayout


def spaced(q: np.ndarray, placed: Sequence[np.ndarray], p: ArenaALayout | ArenaCLayout,
           lo: float, nest: Point, feeder: Point) -> bool:
    """Check the placement rule arenas A and C share.

    ``q`` lies at least ``lo`` inside the walls of layout ``p``, ``p.min_goal_distance`` from
    nest and feeder and ``p.min_separation`` from every point of ``placed`` (centre distances).
    """
    if not inside(q[0], q[1], p.width, p.height, lo):
        return False
    if min(distance(q, nest), distance(q, feeder)) < p.min_goal_distance:
        return False
    return all(distance(q, o) >= p.min_separation for o in placed)


def place(sample: Callable[[], np.ndarray], ok: Callable[[np.ndarray], bool], max_tries: int,
          what: str) -> np.ndarray:
    """Draw ``sample()`` until ``ok`` accepts it, at most ``max_tries`` times.

    ``what`` names the placed thing in the error raised when every draw fails.
    """
    for _ in range(max_tries):
        q = sample()
        if ok(q):
            return q
    raise RuntimeError(f"could not place {what} in {max_tries} tries; relax the constraints")


def place_all(names: Sequence[str], sample: Callable[[], np.ndarray],
              ok: Callable[[np.ndarray, list[np.ndarray]], bool], fixed: list[np.ndarray],
              max_tries: int) -> list[np.ndarray]:
    """Place one point per name by rejection sampling, ``ok(q, placed)`` deciding.

    Sequential placement can paint itself into a corner (the first points taking the room the
    last one needs), so a failed round restarts the whole sequence; ``max_tries`` bounds the
    total number of draws.
    """
    per_item = min(max_tries, 2000)
    for _ in range(max(1, max_tries // per_item)):
        placed: list[np.ndarray] = []
        for _ in names:
            for _ in range(per_item):
                q = sample()
                if ok(q, fixed + placed):
                    placed.append(q)
                    break
            else:
                break
        if len(placed) == len(names):
            return placed
    raise RuntimeError(f"could not place landmarks {', '.join(names)} in {max_tries} draws; "
                       "relax the constraints")
