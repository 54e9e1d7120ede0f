"""The arena as a trace records it, and its drawing under the plots of both kinds."""

from __future__ import annotations

import colorsys
import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from neurosim.plugin import ConfigError, Trace

__all__ = ["ArenaGeometry", "arena_module", "draw_arena", "figure_size", "removed_handle"]


def _listish(value: Any) -> Any:
    """Decode attributes stored as JSON text (empty lists and ragged lists are stored so)."""
    if isinstance(value, str) and value[:1] in "[{":
        try:
            return json.loads(value)
        except ValueError:
            return value
    return value


@dataclass
class ArenaGeometry:
    """The arena as recorded in the attributes of ``/modules/<arena>``.

    Attributes
    ----------
    size : (float, float)
        Width and height (m); the interior is ``[0, w] x [0, h]``.
    nest, feeder : numpy.ndarray
        Disc centres ``(2,)``.
    nest_radius, feeder_radius : float
        Disc radii (m).
    landmark_ids : list of str
        Landmark names, in the order of the ``landmarks`` rows.
    landmark_positions : numpy.ndarray
        ``(L, 2)`` layout positions (before any manipulation).
    landmark_radius : numpy.ndarray
        ``(L,)`` radii (m).
    landmark_hue_deg : numpy.ndarray or None
        ``(L,)`` camera hues, for the landmark colours.
    obstacles : list of numpy.ndarray
        Polygons ``(k, 2)``.
    """

    size: tuple[float, float]
    nest: np.ndarray
    feeder: np.ndarray
    nest_radius: float = 0.10
    feeder_radius: float = 0.05
    landmark_ids: list[str] = field(default_factory=list)
    landmark_positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    landmark_radius: np.ndarray = field(default_factory=lambda: np.zeros(0))
    landmark_hue_deg: np.ndarray | None = None
    obstacles: list[np.ndarray] = field(default_factory=list)

    @classmethod
    def from_attrs(cls, attrs: dict[str, Any]) -> ArenaGeometry:
        """Read the geometry from the module group's attributes.

        Parameters
        ----------
        attrs : dict
            ``Trace.dataset_attrs("modules/<arena>")``.

        Returns
        -------
        ArenaGeometry
            Missing optional entries take the arena's defaults.
        """
        a = {k: _listish(v) for k, v in attrs.items()}
        w, h = (float(v) for v in a["size"])
        ids = [str(v) for v in (a.get("landmark_ids") or [])]
        n = len(ids)
        pos = np.asarray(a.get("landmark_positions") or np.full((n, 2), np.nan), dtype=float)
        pos = pos.reshape(-1, 2) if pos.size else np.zeros((0, 2))
        radius = np.broadcast_to(
            np.asarray(a.get("landmark_radius", 0.04) or 0.04, dtype=float), (n,)
        ).copy()
        hues = a.get("landmark_hue_deg")
        hues = np.asarray(hues, dtype=float).reshape(-1) if hues else None
        obstacles = [np.asarray(p, dtype=float).reshape(-1, 2)
                     for p in (a.get("obstacles") or [])]
        return cls(
            size=(w, h),
            nest=np.asarray(a["nest"], dtype=float),
            feeder=np.asarray(a["feeder"], dtype=float),
            nest_radius=float(a.get("nest_radius", 0.10)),
            feeder_radius=float(a.get("feeder_radius", 0.05)),
            landmark_ids=ids,
            landmark_positions=pos,
            landmark_radius=radius,
            landmark_hue_deg=hues if hues is not None and len(hues) == n else None,
            obstacles=obstacles,
        )

    def landmark_color(self, j: int) -> tuple[float, float, float]:
        """RGB of landmark ``j``: its camera hue, or the ``tab10`` cycle without hues."""
        if self.landmark_hue_deg is not None:
            return colorsys.hsv_to_rgb((self.landmark_hue_deg[j] / 360.0) % 1.0, 0.85, 0.85)
        from matplotlib import colormaps

        r, g, b, _ = colormaps["tab10"](j % 10)
        return r, g, b


def arena_module(trace: Trace, name: str | None = None) -> str:
    """Find the arena module of a trace.

    Parameters
    ----------
    trace : Trace
        The trace.
    name : str, optional
        The process name (``--module``); checked to have arena attributes.

    Returns
    -------
    str
        ``name``, or the first module whose attributes have ``nest`` (and ``size``).

    Raises
    ------
    neurosim.errors.ConfigError
        If there is no such module.
    """
    modules = list(trace.modules)
    if name is not None:
        if name not in modules:
            raise ConfigError(f"no module {name!r} in the trace (recorded: "
                              f"{', '.join(sorted(modules)) or 'none'})", key="--module")
        if "nest" not in trace.dataset_attrs(f"modules/{name}"):
            raise ConfigError(f"module {name!r} has no arena geometry (no 'nest' attribute)",
                              key="--module")
        return name
    for m in modules:
        a = trace.dataset_attrs(f"modules/{m}")
        if "nest" in a and "size" in a:
            return m
    raise ConfigError("no arena module in the trace (no module has 'nest' and 'size' "
                      f"attributes; modules: {', '.join(sorted(modules)) or 'none'})",
                      key="--module")


def draw_arena(ax: Any, geom: ArenaGeometry, landmarks: np.ndarray | None,
               on_image: bool = False) -> None:
    """Draw walls, obstacles, nest, feeder and landmarks on ``ax``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes; their limits, aspect and labels are set to the arena.
    geom : ArenaGeometry
        The arena.
    landmarks : numpy.ndarray or None
        ``(L, 2)`` landmark positions of the episode shown (NaN: removed, drawn hollow at
        its layout place); None draws the layout.
    on_image : bool
        Draw for an image underneath (white labels, unfilled discs).
    """
    from matplotlib.patches import Circle, Polygon, Rectangle

    w, h = geom.size
    ink = "white" if on_image else "black"
    ax.add_patch(Rectangle((0, 0), w, h, fill=False, ec="black", lw=1.5, zorder=5))
    for poly in geom.obstacles:
        ax.add_patch(Polygon(poly, closed=True, fc="0.6", ec="0.3", lw=0.8,
                             alpha=0.9 if not on_image else 0.75, zorder=3))
    for xy, r, fc, name in ((geom.nest, geom.nest_radius, "#c49c94", "nest"),
                            (geom.feeder, geom.feeder_radius, "#98df8a", "feeder")):
        # under the paths, so a path's start at the nest stays visible
        ax.add_patch(Circle((float(xy[0]), float(xy[1])), r, fc="none" if on_image else fc,
                            ec=ink if on_image else "0.35", lw=1.0, zorder=1.5))
        ax.annotate(name, (xy[0], xy[1] - r), xytext=(0, -2), textcoords="offset points",
                    ha="center", va="top", fontsize="small", color=ink, zorder=6)
    layout = geom.landmark_positions
    pos = layout if landmarks is None else np.asarray(landmarks, dtype=float)
    for j, name in enumerate(geom.landmark_ids):
        r = float(geom.landmark_radius[j])
        color = geom.landmark_color(j)
        removed = j >= len(pos) or not np.isfinite(pos[j]).all()
        if not removed:
            at = pos[j]
        elif j < len(layout):
            at = layout[j]
        else:
            continue
        if not np.isfinite(at).all():
            continue
        if removed:  # hollow, dashed, at its layout place
            ax.add_patch(Circle(at, r, fill=False, ec=color, ls="--", lw=1.0, zorder=4))
            tcolor = "0.5" if not on_image else "0.75"
        else:
            ax.add_patch(Circle(at, r, fc=color, ec=ink, lw=0.6, zorder=4))
            tcolor = ink
        ax.annotate(name, at, xytext=(0, 7), textcoords="offset points", ha="center",
                    va="bottom", fontsize="x-small", color=tcolor, zorder=6)
    pad = 0.03 * max(w, h)
    ax.set_xlim(-pad, w + pad)
    ax.set_ylim(-pad, h + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def figure_size(geom: ArenaGeometry, right: float, below: float = 0.0) -> tuple[float, float]:
    """Size a figure for an equal-aspect arena with ``right`` inches beside it, ``below`` under."""
    w, h = geom.size
    width = 8.0
    axes_w = width - 0.9 - right  # 0.9: y label and ticks
    return width, min(10.0, max(3.0, 1.2 + below + axes_w * h / w))


def removed_handle(landmarks: np.ndarray | None) -> list:
    """Return a legend entry for hollow landmarks, if any landmark is removed."""
    from matplotlib.lines import Line2D

    if landmarks is None or np.isfinite(np.asarray(landmarks, dtype=float)).all():
        return []
    return [Line2D([], [], ls="", marker="o", mfc="none", mec="0.4", ms=7,
                   label="removed landmark")]
