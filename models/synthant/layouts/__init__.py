"""Arena layouts (explicit, or generated from a seed) and per-episode landmark manipulations.

Three layout kinds, chosen by ``kind:`` (default ``A``):

``explicit``
    Everything given: arena size, nest, feeder, named landmarks with positions (and optionally
    hues), convex obstacle polygons.
``A``
    Spec §4.1 with the §10.2 correction: a 3 x 3 m arena, nest at (0.4, 0.5), feeder 2.5 m away
    at 35 deg; landmarks ``L1 .. L10`` placed uniformly at random *alongside* the nest -> feeder
    route (projection onto the route in [0, 1], at most ``band`` off the line), at least
    ``min_separation`` apart and ``min_goal_distance`` from nest and feeder (centre to centre).
``C``
    Spec §4.3 with the §10.2 correction: a 3 x 1.2 m corridor, nest right, feeder left, three
    wall-attached 0.2 x 0.45 m blocks alternating between the lower and upper wall that never cut
    the straight nest-feeder line; a fixed middle pair ``M1, M2`` 0.18 m off the line on the side
    away from the middle block; random groups near the nest (``N1..N3``) and near the feeder
    (``F1..F3``) within their x ranges.

Random placements use a generator passed in by the caller (the arena derives it from the system
seed, or from ``seed:`` to fix one arena across system seeds) and plain rejection sampling.

Manipulations are a list of entries applied at the start of an episode, in list order:

.. code-block:: yaml

    manipulations:
      - {run: 22, remove: [M1, M2]}            # run = episode index + 1 (the paper's numbering)
      - {run: 23, restore: [M1, M2]}           # back at their layout positions
      - {episode: 4, move: {L3: [1.2, 0.8]}}   # episode = 0-based index
      - {from_run: 11, displace: [L1, L2, L3], min_shift: 0.5, clearance: 0.2}

Within one entry the order is ``restore``, ``move``, ``remove``, ``displace``. Changes persist
until another entry changes them.
"""

from .arena_a import arena_a
from .arena_c import arena_c, arena_c_obstacles
from .build import build_layout, explicit_layout
from .geometry import (
    clearance_gap,
    inside,
    is_convex,
    point_in_polygon,
    point_polygon_distance,
    point_segment_distance,
)
from .hues import default_hues, snapped_hues
from .manipulations import LandmarkState, Manipulation, apply_manipulations, displace_one
from .params import (
    ArenaALayout,
    ArenaCLayout,
    ExplicitLayout,
    LandmarkGroup,
    LandmarkSpec,
    LayoutParams,
    layout_names,
)
from .resolved import Layout

__all__ = [
    "ArenaALayout",
    "ArenaCLayout",
    "ExplicitLayout",
    "LandmarkGroup",
    "LandmarkSpec",
    "LandmarkState",
    "Layout",
    "LayoutParams",
    "Manipulation",
    "apply_manipulations",
    "arena_a",
    "arena_c",
    "arena_c_obstacles",
    "build_layout",
    "clearance_gap",
    "default_hues",
    "displace_one",
    "explicit_layout",
    "inside",
    "is_convex",
    "layout_names",
    "point_in_polygon",
    "point_polygon_distance",
    "point_segment_distance",
    "snapped_hues",
]
