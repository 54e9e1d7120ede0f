"""Causes of failing seeds, shared by the experiments: cause texts and the failing-seed table.

Each experiment's ``causes`` module gives, for one seed, the criteria it fails and why:
``causes(record, traces) -> {criterion: text}``. A text is one or more *parts* joined by
``"; "``; a part is a *class*, a short fixed text naming the mechanism (e.g. ``"search ended
at the feeder's odour before con reached ε"``), then ``": "`` and the specifics of this seed
(landmark, run, numbers). Class texts hold neither ``": "`` nor ``"; "``, specifics no
``"; "``, so :func:`kinds` reads the classes back from the text and the table counts seeds per
class.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Mapping

SEP = "; "


def cause(kind: str, detail: str = "") -> str:
    """Return one cause part: the class ``kind`` and this seed's specifics ``detail``."""
    return f"{kind}: {detail}" if detail else kind


def join(parts: Iterable[str]) -> str:
    """Return the cause text of several parts (each once, in order)."""
    return SEP.join(dict.fromkeys(parts))


def kinds(text: str) -> list[str]:
    """Return the cause classes of a cause text, each once, in order."""
    return list(dict.fromkeys(p.split(": ", 1)[0] for p in text.split(SEP)))


def table(per_seed: Mapping[int, Mapping[str, str]],
          order: Iterable[str] = ()) -> dict[str, dict[str, object]]:
    """Return the failing-seed table of one experiment.

    Parameters
    ----------
    per_seed : mapping
        Seed -> ``{criterion: cause text}`` of the criteria that seed fails.
    order : iterable of str
        Criteria in the order of the table (those that no seed fails are listed with no
        seeds); criteria not in it follow in the order met.

    Returns
    -------
    dict
        Criterion -> ``seeds`` (failing seeds, ascending), ``counts`` (class -> number of
        failing seeds with it, most frequent first) and ``causes`` (seed, as a string key
        for JSON -> cause text).
    """
    names = list(dict.fromkeys([*order, *(c for cs in per_seed.values() for c in cs)]))
    out: dict[str, dict[str, object]] = {}
    for name in names:
        seeds = sorted(s for s, cs in per_seed.items() if name in cs)
        counts = Counter(k for s in seeds for k in kinds(per_seed[s][name]))
        out[name] = {"seeds": seeds, "counts": dict(counts.most_common()),
                     "causes": {str(s): per_seed[s][name] for s in seeds}}
    return out
