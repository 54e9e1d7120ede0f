"""SyntheticAnt plot kinds for ``neurosim plot``: ``trajectory`` and ``density``.

Both read what :mod:`synthant.arena` records (see its docstring): ``/modules/<arena>/pose``
(``x, y, heading`` per recorded tick), the per-episode ``landmarks`` ``(E, L, 2)`` (NaN rows
for removed landmarks) and the geometry in the attributes of the ``/modules/<arena>`` group
(``size``, ``nest``, ``feeder``, their radii, ``landmark_ids``, ``landmark_positions``,
``landmark_radius``, ``landmark_hue_deg`` and ``obstacles``, a JSON list of polygons).

``trajectory`` (:mod:`~synthant.plots.trajectory`)
    The arena (walls, grey obstacles, nest and feeder discs, landmarks as circles in their
    camera hue, labelled with their ids) and the path of every chosen episode, coloured by
    episode (legend up to 10 episodes, else a colour bar) or by time in the episode
    (``--color time``); circles mark starts and crosses ends.
``density`` (:mod:`~synthant.plots.density`)
    Where the robot spent its time over the chosen episodes: a 2-D histogram of the recorded
    positions, Gaussian-smoothed (``--sigma`` m, ``--bins`` along the longer side) and
    normalised to a probability density (1/m²), under the same arena overlay.

Each kind declares its options (``neurosim plot --help`` lists them): ``--episodes A:B|I,J``
(default: all), ``--module PROCESS`` (default: the first module whose attributes have
``nest``), and ``--sigma``, ``--bins``, ``--color`` as above. Both share the arena as
recorded and its drawing (:mod:`~synthant.plots.arena`) and the choice of episodes
(:mod:`~synthant.plots.episodes`).
"""

from __future__ import annotations

# The kinds register on import, in this order, which `neurosim plot --help` follows when it
# groups their options ("trajectory, density plots:").
from . import trajectory  # noqa: F401

# isort: split
from . import density  # noqa: F401
from .arena import ArenaGeometry, arena_module, draw_arena
from .density import density_grid
from .episodes import episode_paths

__all__ = ["ArenaGeometry", "arena_module", "density_grid", "draw_arena", "episode_paths"]
