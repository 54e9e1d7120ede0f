"""Experiment (b): why a seed fails b1 in a case and reading of θ, from its branch traces.

A seed fails b1's per-seed part when, in some θ it searched in, the middle pair's search
ended without con above ε (T_ε = ∞). The class is how that search ended (the ``search`` end
event's ``ended``); the specifics are the θ values it happened in, its duration and final
con, where it started (its distance from the feeder, in the path-integration frame) and the
landmarks met or found missing during it (con is fed by them).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from neurosim.trace import Trace

from ..causes import cause, join
from .acceptance import seed_passes
from .metrics import EPS
from .protocol import THETAS, Protocol, condition_key

ODOUR = "search ended at the feeder's odour before con reached ε"
TIMEOUT = "timeout during a search that could not regain confidence"
EPISODE_END = "the run ended during the search"
WINDOW_CAP = "the low-confidence search's window cap ended it before con reached ε"
OPEN = "the trace ends during the search"
OTHER = "search ended another way before con reached ε"
ENDED = {"odour": ODOUR, "timeout": TIMEOUT, "episode_end": EPISODE_END,
         "window_cap": WINDOW_CAP, None: OPEN}


#: criteria of seed_passes without causes (none)
LEFT_OUT: tuple[str, ...] = ()


def trace_paths(record: dict[str, Any], expdir: str | Path) -> list[Path]:
    """Return the seed's branch traces (``expdir/traces/confidence_recovery_s<seed>/*.h5``)."""
    return sorted((Path(expdir) / "traces" / f"confidence_recovery_s{record['seed']}")
                  .glob("*.h5"))


def _episode(record: dict[str, Any], case: str) -> int:
    p = Protocol(**record["protocol"])
    return (p.restore_run if case == "low_confidence" else p.remove_run) - 1


def search_events(path: Path, episode: int, landmark: int | None
                  ) -> tuple[list[dict[str, Any]], tuple[float, float]]:
    """Return the events from the start to the end of ``landmark``'s first search of a run.

    Parameters
    ----------
    path : Path
        A branch trace.
    episode : int
        The run's episode index.
    landmark : int or None
        The identity channel of the search (the condition's ``landmark``).

    Returns
    -------
    events, feeder
        The run's events from the search's start event to its end event (or the run's end),
        and the feeder in the path-integration frame (nest at the origin).
    """
    with Trace(path) as t:
        ev = sorted((e for e in t.events() if e["episode"] == episode), key=lambda e: e["tick"])
        arena = t.dataset_attrs("modules/arena")
    feeder = (float(arena["feeder"][0]) - float(arena["nest"][0]),
              float(arena["feeder"][1]) - float(arena["nest"][1]))
    start = next((i for i, e in enumerate(ev) if e["kind"] == "search"
                  and e["payload"].get("phase") == "start"
                  and e["payload"].get("landmark") == landmark), None)
    if start is None:
        return [], feeder
    end = next((i for i in range(start + 1, len(ev)) if ev[i]["kind"] == "search"
                and ev[i]["payload"].get("phase") == "end"), len(ev) - 1)
    return ev[start:end + 1], feeder


def describe_search(events: list[dict[str, Any]], feeder: tuple[float, float],
                    cond: dict[str, Any]) -> str:
    """Return the specifics of one search: duration, con, start distance, landmarks met."""
    dur = cond.get("duration")
    con = cond.get("con_end")
    text = [f"after {dur:.1f} s" if dur is not None else "never ended",
            f"con {con:.2f}" if con is not None else "con unknown"]
    if events:
        p = events[0]["payload"]
        text.append(f"started {math.hypot(p['x'] - feeder[0], p['y'] - feeder[1]):.2f} m "
                    "from the feeder")
        meetings = [e["payload"]["label"] for e in events[1:] if e["kind"] == "encounter"]
        met = list(dict.fromkeys(meetings))
        miss = list(dict.fromkeys(e["payload"]["label"] for e in events
                                  if e["kind"] == "missing"))
        text.append(f"met {' '.join(met)} ({len(meetings)} meetings)" if len(meetings) > 1
                    else f"met {met[0]}" if met else "met no landmark")
        if miss:
            text.append(f"missing {' '.join(miss)}")
    return ", ".join(text)


def causes(record: dict[str, Any], traces: list[Path]) -> dict[str, str]:
    """Return ``{criterion: cause}`` for every b1 case × reading seed ``record`` fails.

    Parameters
    ----------
    record : dict
        The seed's record (:func:`synthant.paper.confidence_recovery.run_seed`).
    traces : list of Path
        The seed's branch traces (:func:`trace_paths`); the one of a condition is
        ``<case>_<reading>_<θ>.h5``.
    """
    by_name = {p.stem: p for p in traces}
    searches = {}
    for key, c in record["conditions"].items():
        path = by_name.get(key.replace("/", "_"))
        if path is not None and c["searched"] and c["t_eps"] is None:
            searches[key] = search_events(path, _episode(record, c["case"]), c.get("landmark"))
    return explain(record, searches)


def explain(record: dict[str, Any], searches: dict[str, tuple[list[dict[str, Any]],
                                                              tuple[float, float]]]
            ) -> dict[str, str]:
    """Return ``{criterion: cause}`` of :func:`causes` from what it read of the traces.

    ``searches`` maps a condition's key to its :func:`search_events` (conditions without
    an entry are described from the record alone).
    """
    out: dict[str, str] = {}
    for name, ok in seed_passes(record).items():
        if ok is not False:
            continue
        case, reading = name[3:-1].split("/")
        groups: dict[tuple[str, str], list[str]] = {}
        for th in THETAS:
            key = condition_key(case, reading, th)
            c = record["conditions"].get(key)
            if c is None or not c["searched"] or c["t_eps"] is not None:
                continue
            kind = ENDED.get(c["ended"], OTHER)
            ev, feeder = searches.get(key, ([], (math.nan, math.nan)))
            detail = describe_search(ev, feeder, c)
            if c["ended"] == "confident":  # ended confident, yet not above ε at its end
                detail += f" (not above ε = {EPS:g})"
            groups.setdefault((kind, detail), []).append(f"{th:g}")
        out[name] = join(cause(kind, f"θ = {', '.join(ths)} s: {detail}")
                         for (kind, detail), ths in groups.items())
    return out
