"""Parameters of the contextual module (``synthant.contextual``)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, PositiveFloat, PositiveInt, model_validator

from neurosim.plugin import Params

from ..levy import LevyParams
from ..memory import MemoryParams

#: memory parameters that are facts of the arena, read from its published geometry
ARENA_FACTS = ("diagonal", "r_det", "hysteresis")


class ContextualParams(Params):
    """Parameters of ``synthant.contextual``.

    The arena's geometry (landmark radius, camera pixel width, r_det and its hysteresis, the
    arena diagonal) is not a parameter here: the module reads it from the system's
    ``synthant.arena`` module (:meth:`synthant.arena.Arena.geometry`).

    Attributes
    ----------
    memory : MemoryParams
        The contextual memory (model.md §1.5, §2, §10 defaults); its ``diagonal``, ``r_det`` and
        ``hysteresis`` come from the arena and may not be set.
    search : LevyParams
        The modified Lévy search (docs/model.md §3).
    channels, sectors, hda_cells : int
        Sizes of the identity, bearing and HDA/compass ports (24, 36, 8).
    answer_angles, answer_distances : int
        Size of the ``answer`` grid (36 × 20).
    features : {"one_hot", "encounter_id"}
        Feature vector e of an encounter.
    target_origin : {"landmark", "robot"}
        Where the memory target's displacement is counted from (see the module notes).
    violation_search : {"missing", "low_confidence", "off"}
        Search started by a displaced landmark of r ≥ r_low.
    lc_origin : {"robot", "landmark"}
        Where a low-confidence search is anchored: the robot's position at the encounter (the
        manipulation point, as every search), or the landmark's perceived position p_obs ("a
        low intensity search at the low confidence landmark", Fig. 8G).
    landmarks : dict of str to float, optional
        Landmark name → hue (deg), as in the arena (its ``landmark_hue_deg`` attr). Each name
        labels the identity channel nearest its hue, and the per-episode datasets get one
        column per landmark (attr ``landmark_ids`` = the names). Default: one column per
        channel, labelled ``hue_000``, ``hue_015``, ...
    search_steer_length : float
        Length (m) the search target is written with (its direction is the search's). The
        circuit turns by 2 D sin e for a target of length D, so 0.5 m gives the §1.2 primitive
        ω = ω_max sin e for every flight. With the true remaining flight length (median
        0.1 m, eq. 11) the robot hardly turned and a "search" drove nearly straight on.
    """

    memory: MemoryParams = Field(default_factory=MemoryParams)
    search: LevyParams = Field(default_factory=LevyParams)
    channels: PositiveInt = 24
    sectors: PositiveInt = 36
    hda_cells: int = Field(8, ge=3)
    answer_angles: PositiveInt = 36
    answer_distances: int = Field(20, ge=2)
    features: Literal["one_hot", "encounter_id"] = "one_hot"
    target_origin: Literal["landmark", "robot"] = "landmark"
    violation_search: Literal["missing", "low_confidence", "off"] = "missing"
    lc_origin: Literal["robot", "landmark"] = "robot"
    landmarks: dict[str, float] | None = None
    search_steer_length: PositiveFloat = 0.5

    @model_validator(mode="after")
    def _no_arena_facts(self) -> ContextualParams:
        given = [k for k in ARENA_FACTS if k in self.memory.model_fields_set]
        if given:
            raise ValueError(f"memory: {', '.join(given)} come(s) from the arena "
                             "(synthant.arena: arena size, encounter radius and hysteresis)")
        return self
