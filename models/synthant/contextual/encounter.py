"""An encounter as the adaptive layer delivers it: identity, range and bearing at its onset.

The adaptive layer (``systems/synthant/adaptive.yaml``) latches, per hue channel k, the apparent
size and the sector profile of the onset image of each encounter, and raises ``encounter_id``
channel k on the tick both are there. So one rising edge of channel k is one encounter, and
its geometry is read on that same tick; nothing here waits, filters or re-arms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from neurosim.plugin import SimulationError

from ..arena import ArenaFacts
from ..popcode import centroid_angle


def landmark_range(size: float, radius: float, pixel_width: float) -> float:
    """Range ρ = R / sin(size · pixel_width / 2) of a landmark of ``size`` pixels (m).

    Parameters
    ----------
    size : float
        Apparent size in pixels (> 0).
    radius : float
        Landmark radius R (m).
    pixel_width : float
        Angle one pixel covers (rad).
    """
    half = min(math.pi, size * pixel_width) / 2.0
    return radius / math.sin(half)


@dataclass(frozen=True)
class Encounter:
    """One encounter: identity channel, range ρ (m), egocentric bearing β (rad), p_obs."""

    channel: int
    range: float
    bearing: float
    p_obs: np.ndarray


def encounter_at(channel: int, size: ArrayLike, bearing: ArrayLike, position: np.ndarray,
                 heading: float, facts: ArenaFacts) -> Encounter:
    """Read the latched geometry of channel ``channel`` into an :class:`Encounter`.

    Parameters
    ----------
    channel : int
        The hue channel whose ``encounter_id`` rose.
    size : array_like
        ``encounter_size``, pixels per channel.
    bearing : array_like
        ``encounter_bearing`` as ``(channels, sectors)``: the sector profile of each channel.
    position, heading : numpy.ndarray, float
        PI position and compass heading the onset image was seen from: p_obs = position +
        ρ (cos, sin)(θ + β) (docs/model.md §1.4).
    facts : ArenaFacts
        The arena's landmark radius and pixel width.

    Raises
    ------
    SimulationError
        When the latch of a rising channel is empty: the circuit breaks its contract.
    """
    s = float(np.asarray(size)[channel])
    beta = centroid_angle(np.asarray(bearing)[channel])
    if not s > 0 or beta is None:
        raise SimulationError(f"encounter on hue channel {channel} without its latched size "
                              f"({s}) or bearing: check adaptive.yaml's latches")
    rho = landmark_range(s, facts.landmark_radius, facts.pixel_width)
    ang = heading + beta
    p_obs = position + rho * np.array([math.cos(ang), math.sin(ang)])
    return Encounter(channel, rho, beta, p_obs)
