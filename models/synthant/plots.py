"""SyntheticAnt plot kinds for ``neurosim plot``: ``trajectory`` and ``density``.

Both read what :mod:`synthant.arena` records (see its docstring): ``/modules/<arena>/pose``
(``x, y, heading`` per recorded tick), the per-episode ``landmarks`` ``(E, L, 2)`` (NaN rows
for removed landmarks) and the geometry in the attributes of the ``/modules/<arena>`` group
(``size``, ``nest``, ``feeder``, their radii, ``landmark_ids``, ``landmark_positions``,
``landmark_radius``, ``landmark_hue_deg`` and ``obstacles``, a JSON list of polygons).

``trajectory``
    The arena (walls, grey obstacles, nest and feeder discs, landmarks as circles in their
    camera hue, labelled with their ids) and the path of every chosen episode, coloured by
    episode (legend up to 10 episodes, else a colour bar) or by time in the episode
    (``--color time``); circles mark starts and crosses ends.
``density``
    Where the robot spent its time over the chosen episodes: a 2-D histogram of the recorded
    positions, Gaussian-smoothed (``--sigma`` m, ``--bins`` along the longer side) and
    normalised to a probability density (1/m²), under the same arena overlay.

Each kind declares its options (``neurosim plot --help`` lists them): ``--episodes A:B|I,J``
(default: all), ``--module PROCESS`` (default: the first module whose attributes have
``nest``), and ``--sigma``, ``--bins``, ``--color`` as above.
"""

from __future__ import annotations

import argparse
import colorsys
import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from neurosim.plugin import (
    ConfigError,
    Trace,
    episode_rows,
    new_figure,
    plot_kind,
    plot_option,
    select_episodes,
)

__all__ = ["ArenaGeometry", "arena_module", "density_grid", "episode_paths"]

DEFAULT_SIGMA = 0.05  # m
DEFAULT_BINS = 100  # along the longer side
MAX_LEGEND = 10  # episodes; more get a colour bar

#: the options both kinds read
_EPISODE_OPTIONS = (
    plot_option("--episodes", "episode indices: a range A:B (B excluded; ends optional, "
                              "negative counts from the last) or a list 0,3,7 (default: all)",
                metavar="A:B|I,J,..."),
    plot_option("--module", "the arena module (process name) whose data to plot (default: the "
                            "first with a nest)", metavar="PROCESS"),
)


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


def episode_paths(ticks: np.ndarray, pose: np.ndarray, episodes: list[dict]
                  ) -> dict[int, np.ndarray]:
    """Split the recorded poses by episode.

    Parameters
    ----------
    ticks : numpy.ndarray
        ``(T,)`` recorded ticks.
    pose : numpy.ndarray
        ``(T, 3)`` recorded ``x, y, heading``.
    episodes : list of dict
        ``Trace.episodes`` (``index``, ``start_tick``, ``end_tick`` inclusive).

    Returns
    -------
    dict of int to numpy.ndarray
        Episode index → its ``(n, 3)`` poses (an episode still running at the end of the
        trace is included under the next index). Episodes with no recorded row are left out.
    """
    n = min(len(ticks), len(pose))
    return {i: pose[rows] for i, rows in episode_rows(ticks[:n], episodes)
            if rows.stop > rows.start}


def density_grid(xy: np.ndarray, size: tuple[float, float], bins: int = DEFAULT_BINS,
                 sigma: float = DEFAULT_SIGMA) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smoothed occupancy as a probability density over the arena.

    Parameters
    ----------
    xy : numpy.ndarray
        ``(n, 2)`` positions, one per recorded tick (equal time weights; NaN rows ignored).
    size : (float, float)
        Arena width and height (m).
    bins : int
        Bins along the longer side; bins are square.
    sigma : float
        S.d. of the Gaussian smoothing (m); 0 for none. The walls reflect the kernel, so no
        probability leaks out of the arena.

    Returns
    -------
    density : numpy.ndarray
        ``(nx, ny)`` density (1/m²); ``density.sum() * dx * dy == 1``.
    xedges, ynedges : numpy.ndarray
        Bin edges (m).

    Raises
    ------
    ValueError
        If there is no finite position, ``bins < 1`` or ``sigma < 0``.
    """
    from scipy.ndimage import gaussian_filter

    if bins < 1:
        raise ValueError("bins must be at least 1")
    if sigma < 0:
        raise ValueError("sigma must be >= 0")
    w, h = size
    step = max(w, h) / bins
    nx, ny = max(1, round(w / step)), max(1, round(h / step))
    xedges, yedges = np.linspace(0.0, w, nx + 1), np.linspace(0.0, h, ny + 1)
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    xy = xy[np.isfinite(xy).all(axis=1)]
    if len(xy) == 0:
        raise ValueError("no finite positions")
    # Positions on or just outside a wall (the robot's centre never is) go to the edge bins.
    x = np.clip(xy[:, 0], 0.0, np.nextafter(w, 0.0))
    y = np.clip(xy[:, 1], 0.0, np.nextafter(h, 0.0))
    hist, _, _ = np.histogram2d(x, y, bins=(xedges, yedges))
    dx, dy = w / nx, h / ny
    if sigma > 0:
        hist = gaussian_filter(hist, sigma=(sigma / dx, sigma / dy), mode="reflect")
    return hist / (hist.sum() * dx * dy), xedges, yedges


# ------------------------------------------------------------------------------ drawing


def _draw_arena(ax: Any, geom: ArenaGeometry, landmarks: np.ndarray | None,
                on_image: bool = False) -> None:
    """Walls, obstacles, nest, feeder and landmarks (``landmarks`` ``(L, 2)``, NaN: removed)."""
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


def _episode_landmarks(trace: Trace, module: str, episodes: list[dict], shown: int
                       ) -> np.ndarray | None:
    """Return the landmark positions of episode ``shown`` (``None`` if not recorded)."""
    if "landmarks" not in trace.modules.get(module, {}):
        return None
    rows = [k for k, e in enumerate(episodes) if e["index"] == shown]
    if not rows:
        return None
    table = trace.module(module, "landmarks")
    return table[rows[0]] if rows[0] < len(table) else None


def _describe(chosen: list[int]) -> str:
    if len(chosen) == 1:
        return f"episode {chosen[0]}"
    if chosen == list(range(chosen[0], chosen[-1] + 1)):
        return f"episodes {chosen[0]}\u2013{chosen[-1]}"
    text = ", ".join(str(i) for i in chosen[:8])
    return f"episodes {text}{', ...' if len(chosen) > 8 else ''}"


def _load(trace: Trace, args: argparse.Namespace
          ) -> tuple[ArenaGeometry, dict[int, np.ndarray], np.ndarray | None]:
    """Return the geometry, the chosen episodes' paths and the landmarks to draw."""
    module = arena_module(trace, args.module)
    geom = ArenaGeometry.from_attrs(trace.dataset_attrs(f"modules/{module}"))
    if "pose" not in trace.modules[module]:
        raise ConfigError(f"module {module!r} recorded no 'pose'", key="--module")
    episodes = trace.episodes
    paths = episode_paths(trace.ticks, trace.module(module, "pose"), episodes)
    if not paths:
        raise ConfigError("the trace has no recorded poses")
    chosen = select_episodes(args.episodes, list(paths))
    landmarks = _episode_landmarks(trace, module, episodes, chosen[-1])
    return geom, {i: paths[i] for i in chosen}, landmarks


def _suptitle(fig: Any, trace: Trace, args: argparse.Namespace, what: str) -> None:
    name = trace.attrs.get("system_name", trace.path.stem)
    fig.suptitle(args.title or f"{name}: {what}")


def _figsize(geom: ArenaGeometry, right: float, below: float = 0.0) -> tuple[float, float]:
    """Size a figure for an equal-aspect arena with ``right`` inches beside it, ``below`` under."""
    w, h = geom.size
    width = 8.0
    axes_w = width - 0.9 - right  # 0.9: y label and ticks
    return width, min(10.0, max(3.0, 1.2 + below + axes_w * h / w))


def _removed_handle(landmarks: np.ndarray | None) -> list:
    """Return a legend entry for hollow landmarks, if any landmark is removed."""
    from matplotlib.lines import Line2D

    if landmarks is None or np.isfinite(np.asarray(landmarks, dtype=float)).all():
        return []
    return [Line2D([], [], ls="", marker="o", mfc="none", mec="0.4", ms=7,
                   label="removed landmark")]


# ------------------------------------------------------------------------------ kinds


@plot_kind("trajectory", *_EPISODE_OPTIONS,
           plot_option("--color", "colour paths by episode or by time in the episode "
                                  "[episode]", choices=["episode", "time"], default="episode"))
def trajectory(trace: Trace, args: argparse.Namespace) -> Any:
    """Arena, landmarks and the robot's path in each chosen episode.

    Parameters
    ----------
    trace : Trace
        A trace with a ``synthant.arena`` module.
    args : argparse.Namespace
        ``episodes``, ``module``, ``color`` (``"episode"`` or ``"time"``), ``title``.

    Returns
    -------
    matplotlib.figure.Figure
        Landmarks are drawn where they were in the last chosen episode (removed ones hollow
        at their layout place).
    """
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.collections import LineCollection
    from matplotlib.colors import BoundaryNorm, Normalize
    from matplotlib.lines import Line2D
    from matplotlib.ticker import MaxNLocator

    geom, paths, landmarks = _load(trace, args)
    chosen = list(paths)
    by_time = args.color == "time"
    legend = not by_time and len(chosen) <= MAX_LEGEND
    fig = new_figure(_figsize(geom, right=2.6 if legend else 1.3, below=0.0 if legend else 0.4))
    ax = fig.add_subplot()
    _draw_arena(ax, geom, landmarks)
    outcomes = {e["index"]: e["outcome"] for e in trace.episodes}
    dt = trace.dt * float(trace.attrs.get("record_every", 1))
    if by_time:
        cmap = colormaps["viridis"]
        longest = max(len(p) for p in paths.values())
        norm = Normalize(0.0, max(dt * (longest - 1), dt))
    elif legend:
        cmap, norm = colormaps["tab10"], None
    else:
        cmap = colormaps["viridis"]
        edges = np.arange(chosen[0] - 0.5, chosen[-1] + 1.0)
        norm = (BoundaryNorm(edges, cmap.N) if len(edges) <= 64
                else Normalize(chosen[0], chosen[-1]))
    handles = []
    color: Any  # a matplotlib colour: a name or an RGBA tuple
    for k, (i, p) in enumerate(paths.items()):
        xy = p[:, :2]
        if by_time:
            segs = np.stack([xy[:-1], xy[1:]], axis=1)
            lc = LineCollection(list(segs), cmap=cmap, norm=norm, lw=1.2, zorder=2)
            lc.set_array(dt * np.arange(len(segs)))
            ax.add_collection(lc)
            color = "0.2"
        else:
            color = cmap(k % 10) if norm is None else cmap(norm(i))  # no norm: the legend
            ax.plot(xy[:, 0], xy[:, 1], color=color, lw=1.2, alpha=0.9, zorder=2)
        ax.plot(*xy[0], "o", ms=5, mfc="white", mec=color, mew=1.2, zorder=7)
        ax.plot(*xy[-1], "x", ms=6, color=color, mew=1.5, zorder=7)
        if legend:
            outcome = outcomes.get(i, "running")
            handles.append(Line2D([], [], color=color, lw=1.5,
                                  label=f"ep {i}: {outcome}, {dt * (len(p) - 1):.1f} s"))
    marks = [Line2D([], [], ls="", marker="o", mfc="white", mec="0.2", label="start"),
             Line2D([], [], ls="", marker="x", color="0.2", label="end"),
             *_removed_handle(landmarks)]
    if legend:
        ax.legend(handles=handles + marks, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  fontsize="small", frameon=False)
    else:
        fig.legend(handles=marks, loc="outside lower center", ncol=len(marks),
                   fontsize="small", frameon=False)
        if by_time:
            fig.colorbar(lc, ax=ax, label="time in episode (s)", shrink=0.8, pad=0.02)
        else:
            cb = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, label="episode",
                              shrink=0.8, pad=0.02)
            cb.ax.yaxis.set_major_locator(MaxNLocator(nbins=8, integer=True))
            cb.ax.minorticks_off()
    _suptitle(fig, trace, args, f"trajectories, {_describe(chosen)}")
    return fig


@plot_kind("density", *_EPISODE_OPTIONS,
           plot_option("--sigma", f"Gaussian smoothing s.d. in metres [{DEFAULT_SIGMA}]",
                       type=float, default=DEFAULT_SIGMA, metavar="M"),
           plot_option("--bins", f"bins along the longer side of the arena [{DEFAULT_BINS}]",
                       type=int, default=DEFAULT_BINS, metavar="N"),
           plot_option("--vmin", "lower end of the colour scale", type=float),
           plot_option("--vmax", "upper end of the colour scale", type=float))
def density(trace: Trace, args: argparse.Namespace) -> Any:
    """Occupancy heat map: probability density of the robot's position over the episodes.

    Parameters
    ----------
    trace : Trace
        A trace with a ``synthant.arena`` module.
    args : argparse.Namespace
        ``episodes``, ``module``, ``sigma`` (m, default 0.05), ``bins`` (default 100 along the
        longer side), ``vmin``/``vmax``, ``title``.

    Returns
    -------
    matplotlib.figure.Figure
        The density (1/m²) as an image with the arena drawn over it.
    """
    sigma, bins = float(args.sigma), int(args.bins)
    if sigma < 0:
        raise ConfigError(f"--sigma must be >= 0 (metres), not {sigma}", key="--sigma")
    if bins < 1:
        raise ConfigError(f"--bins must be at least 1, not {bins}", key="--bins")
    geom, paths, landmarks = _load(trace, args)
    xy = np.concatenate([p[:, :2] for p in paths.values()])
    try:
        dens, xe, ye = density_grid(xy, geom.size, bins=bins, sigma=sigma)
    except ValueError as e:
        raise ConfigError(f"cannot compute a density: {e}") from None
    fig = new_figure(_figsize(geom, right=1.3, below=0.4))
    ax = fig.add_subplot()
    im = ax.imshow(dens.T, origin="lower", extent=(xe[0], xe[-1], ye[0], ye[-1]),
                   cmap="magma", interpolation="nearest", zorder=1,
                   vmin=args.vmin, vmax=args.vmax)
    _draw_arena(ax, geom, landmarks, on_image=True)
    fig.colorbar(im, ax=ax, label="probability density (1/m\u00b2)", shrink=0.8, pad=0.02)
    removed = _removed_handle(landmarks)
    if removed:
        fig.legend(handles=removed, loc="outside lower center", fontsize="small",
                   frameon=False)
    chosen = list(paths)
    smooth = f"\u03c3 = {sigma * 100:g} cm" if sigma > 0 else "unsmoothed"
    _suptitle(fig, trace, args, f"occupancy, {_describe(chosen)} ({len(xy)} positions, "
                                f"{smooth})")
    return fig
