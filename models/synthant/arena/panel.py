"""The arena's panel in the live view (``neurosim view``; neurosim/view/PROTOCOL.md "Panels").

The scene is what the layout fixes (walls, nest, feeder, landmarks as built, obstacles, the
odour field's parameters); the per-frame state is the robot's pose, where the landmarks are
now (moved or removed by the episode's manipulations) and, when a module running the modified
Lévy search is a peer, its anchors and current flight target. The search works in the path
integrator's frame; its points are drawn in the arena's frame by the offset between the
robot's pose and the integrator's position (so they sit where the ant believes they are).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from ..levy import LevySearch

if TYPE_CHECKING:
    from .module import Arena

#: the most recent search anchors a frame carries (a search leaves a few dozen)
MAX_ANCHORS = 64


def scene(arena: Arena) -> dict[str, Any]:
    """Return the static scene of ``arena`` (kind ``"arena"``)."""
    lay, p = arena.layout, arena.params
    w, h = float(lay.width), float(lay.height)
    return {
        "size": [w, h],
        "walls": [[0.0, 0.0, w, 0.0], [w, 0.0, w, h], [w, h, 0.0, h], [0.0, h, 0.0, 0.0]],
        "nest": {"xy": [float(v) for v in lay.nest], "r": float(lay.nest_radius)},
        "feeder": {"xy": [float(v) for v in lay.feeder], "r": float(lay.feeder_radius)},
        "landmarks": [{"name": name, "xy": [float(v) for v in xy], "r": float(r),
                       "hue_deg": float(np.rad2deg(hue)), "removed": False}
                      for name, xy, r, hue in zip(lay.names, lay.positions, lay.radii,
                                                  lay.hues, strict=True)],
        "obstacles": [np.asarray(o, dtype=float).tolist() for o in lay.obstacles],
        "odour": {"source": [float(v) for v in lay.feeder], "sigma": float(p.odour.sigma)},
        "robot_radius": float(p.robot.radius),
    }


def state(arena: Arena) -> dict[str, Any]:
    """Return the per-frame state: pose, landmarks now, and the search if a peer runs one."""
    lm = arena.landmarks
    out: dict[str, Any] = {
        "pose": [float(v) for v in arena.pose],
        "landmarks": [{"name": name, "xy": [float(v) for v in xy], "removed": not bool(on)}
                      for name, xy, on in zip(arena.layout.names, lm.positions, lm.present,
                                              strict=True)],
    }
    for peer in arena.ctx.peers.values():
        search = getattr(peer, "search", None)
        position = getattr(peer, "position", None)
        if isinstance(search, LevySearch) and position is not None:
            out["search"] = _search(search, arena.pose[:2] - np.asarray(position, dtype=float))
            break
    return out


def _search(search: LevySearch, offset: np.ndarray) -> dict[str, Any]:
    """Return the anchors and target of ``search`` moved by ``offset`` into the arena."""
    dx, dy = float(offset[0]), float(offset[1])
    anchors = [[a.x + dx, a.y + dy] for a in search.anchors[-MAX_ANCHORS:]]
    flight = search.flight if search.active else None
    target = None
    if flight is not None:
        tx, ty = (float(v) for v in flight["target"])
        target = [tx + dx, ty + dy]
    return {"active": search.active, "anchors": anchors, "target": target}


def replay(rows: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """Return the per-frame state of a replay: the recorded pose."""
    pose = rows.get("pose")
    return {} if pose is None else {"pose": [float(v) for v in np.asarray(pose).ravel()[:3]]}
