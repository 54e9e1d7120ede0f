"""What the SyntheticAnt's recorded data means, for exports (``neurosim export``, NWB).

The engine exports every dataset generically; these hints (returned by the modules'
``export_hints``) say which columns are the robot's position and heading, where nest, feeder
and landmarks are, and the per-run measures of the paper: the task resolution time (arena)
and whether the run searched (contextual layer).

Frames: the arena's positions are in metres in the arena frame (origin at the arena's corner,
x along its width, y along its height); headings are radians counter-clockwise from +x. The
contextual layer's decoded position is the path integrator's estimate, in metres from the
nest along the same axes.
"""

from __future__ import annotations

import numpy as np

from neurosim.plugin import (
    ExportHints,
    HeadingHint,
    PointsHint,
    PositionHint,
    Trace,
    TrialColumn,
)

__all__ = ["arena_hints", "contextual_hints", "route_noise_hints"]

ARENA_FRAME = ("arena frame: origin at the arena's corner, x along its width, y along its "
               "height (metres)")
HEADING_FRAME = "radians counter-clockwise from the arena's +x axis, in (-pi, pi]"
NEST_FRAME = "path-integration frame: metres from the nest, axes of the arena frame"


def _per_episode_events(trace: Trace, kind: str) -> list[list[dict]]:
    """Payloads of the events of ``kind``, one list per complete episode."""
    out: list[list[dict]] = [[] for _ in range(trace.n_episodes)]
    for e in trace.events(kind):
        if 0 <= e["episode"] < len(out):
            out[e["episode"]].append(e["payload"] or {})
    return out


def arena_hints(trace: Trace, name: str) -> ExportHints:
    """Hints of a ``synthant.arena`` process ``name``: pose, heading, sites, landmarks, time."""
    a = trace.dataset_attrs(f"modules/{name}")
    hints = ExportHints(
        positions=[PositionHint("pose", (0, 1), "position", "centre of the robot's disc",
                                ARENA_FRAME)],
        headings=[HeadingHint("pose", 2, "heading", "heading of the robot", HEADING_FRAME)],
        units={"pose": "m, m, rad"},
    )
    if "nest" in a and "feeder" in a:
        hints.points.append(PointsHint(
            "sites", "nest and feeder", ARENA_FRAME, ["nest", "feeder"],
            np.array([a["nest"], a["feeder"]], dtype=float),
            radii=np.array([a.get("nest_radius", np.nan), a.get("feeder_radius", np.nan)])))
    if "landmarks" in trace.modules.get(name, {}):
        ids = trace.dataset_attrs(f"modules/{name}/landmarks").get("landmark_ids", [])
        radii = a.get("landmark_radius")
        hints.points.append(PointsHint(
            "landmarks", "landmark positions of each run (after its manipulations)",
            ARENA_FRAME, [str(i) for i in ids], trace.module(name, "landmarks"),
            radii=None if radii is None else np.asarray(radii, dtype=float), key="landmarks"))
    goals = _per_episode_events(trace, "goal")
    hints.trial_columns.append(TrialColumn(
        "resolution_time",
        "task resolution time: seconds from the run's start to the feeder contact "
        "(NaN: the run did not reach the feeder)",
        np.array([float(g[0].get("t", np.nan)) if g else np.nan for g in goals])))
    return hints


def contextual_hints(trace: Trace, name: str) -> ExportHints:
    """Hints of a ``synthant.contextual`` process: search, encounters, violations per run."""
    searches = [[p for p in ps if p.get("phase") == "start"]
                for ps in _per_episode_events(trace, "search")]
    encounters = _per_episode_events(trace, "encounter")
    violations = _per_episode_events(trace, "violation")
    labels = trace.dataset_attrs(f"modules/{name}").get("mode_labels", [])
    codes = ", ".join(f"{i} {label}" for i, label in enumerate(labels))
    return ExportHints(
        trial_columns=[
            TrialColumn("searched", "whether the run started a Levy search",
                        np.array([bool(s) for s in searches])),
            TrialColumn("searches", "number of Levy searches started in the run",
                        np.array([len(s) for s in searches], dtype=np.int64)),
            TrialColumn("encounters", "number of landmark encounters in the run",
                        np.array([len(e) for e in encounters], dtype=np.int64)),
            TrialColumn("violations", "number of expectation violations (eq. 12) in the run",
                        np.array([len(v) for v in violations], dtype=np.int64)),
        ],
        units={"position": "meters", "mode": "code", "reliability": "1", "t_ret": "run",
               "goal_vectors": "meters"},
        descriptions={
            "position": f"position decoded from the global HDA ({NEST_FRAME})",
            "mode": f"behaviour the circuit drove (codes: {codes})",
            "reliability": "landmark reliability r at the run's end, one column per landmark",
            "t_ret": "last run in which each landmark was met",
            "goal_vectors": "landmark -> feeder vector (x, y) per landmark, metres",
        },
    )


def route_noise_hints(trace: Trace, name: str) -> ExportHints:
    """Hints of a ``synthant.route_noise`` process: the heading noise is in radians."""
    return ExportHints(units={"heading_noise": "radians"},
                       descriptions={"heading_noise": "Ornstein-Uhlenbeck heading noise n"})
