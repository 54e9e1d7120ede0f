"""The arena's published geometry: the facts other modules derive from the arena's parameters.

The contextual module and the memory need the landmark radius (range from apparent size), the
camera's pixel width, the encounter radius r_det and the arena diagonal (the memory's distance
scale). They read them from :meth:`synthant.arena.Arena.geometry` through ``ctx.peers`` at
``init()`` instead of repeating them as parameters of their own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ArenaFacts:
    """Geometry of one built arena (SI units, radians).

    Attributes
    ----------
    width, height : float
        Arena interior ``[0, width] x [0, height]`` (m).
    diagonal : float
        ``hypot(width, height)`` (m): the largest distance two points of the arena can have.
    landmark_radius : float
        Radius R of the landmark cylinders (m); every landmark of a layout has it.
    pixels : int
        Camera pixels.
    pixel_width : float
        Angle one camera pixel covers (rad): ``fov / pixels`` (2 deg by default).
    r_det : float
        Encounter radius (m, centre to centre): a landmark nearer than this is encountered.
    hysteresis : float
        A new encounter of the same landmark needs the robot beyond ``r_det + hysteresis`` first
        (m).
    robot_radius : float
        Radius of the robot's disc (m).
    """

    width: float
    height: float
    diagonal: float
    landmark_radius: float
    pixels: int
    pixel_width: float
    r_det: float
    hysteresis: float
    robot_radius: float

    def landmark_pixels(self, distance: float) -> float:
        """Width (pixels) of a landmark whose centre is ``distance`` m away.

        ``2 asin(R / d) / pixel_width``; the whole field of view at or inside the landmark.
        """
        if distance <= self.landmark_radius:
            return math.pi * 2.0 / self.pixel_width
        return 2.0 * math.asin(self.landmark_radius / distance) / self.pixel_width
