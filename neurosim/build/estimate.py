"""Estimate: the cells, synapses and memory a spec will build, before anything is allocated.

A system file is untrusted input: ``shape: [10000000, 1000000]`` or an all-to-all connection
of such groups would otherwise end in numpy's ``MemoryError: Unable to allocate 1.42 PiB``
(or take the machine's memory with it). Everything here is closed form on the spec: group
sizes from their shapes, synapse counts from :meth:`Pattern.count` (the pairs) times
:meth:`Arborization.most_cells` (the cells around each pair) and the expected share the
``initialization_probability`` keeps, so a count of 10¹³ costs no more than one of 10.

The memory model (bytes, measured with ``tracemalloc`` on the builds of large ``all_to_all``
connections and groups, both backends):

* a cell: one float64 per state of its neuron type, three per delay slot of the input rings,
  one module output, one more for the schedule's buffers;
* a synapse: pre, post, distance, delay, gain and initial weight, its synapse states, its CSR
  entry (value and column) and the compiled backend's copies (11 words plus its states);
* while one connection is expanded: 80 bytes per candidate cell (the pattern's point pairs,
  the arborization's cell lists and the placement's temporaries), for the largest connection
  only, as connections are built one after another;
* recording: two blocks of at least 4 MiB of rows (the recorder's double buffer).

:func:`check_fits` refuses a schedule cycle longer than :data:`CYCLE_LIMIT` ticks, and a spec
whose estimate exceeds the memory the machine has available
(``MemAvailable`` of ``/proc/meminfo``, and the cgroup's limit where there is one), or the
``NEUROSIM_MEMORY_LIMIT`` environment variable (bytes, or with a K, M, G or T suffix).
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import BuildError, ConfigError, Location
from ..spec.schema import ConnectionSpec, SystemSpec
from .layout import schedule_cycle, topology_of

__all__ = ["CYCLE_LIMIT", "LIMIT_ENV", "Estimate", "available_memory", "check_fits", "estimate",
           "format_bytes"]

#: The environment variable that overrides the memory a build may use.
LIMIT_ENV = "NEUROSIM_MEMORY_LIMIT"
#: Longest schedule cycle in ticks (see :func:`_check_cycle`).
CYCLE_LIMIT = 10_000

_WORD = 8
_SYNAPSE_WORDS = 11
_CANDIDATE_BYTES = 80
_RECORD_BLOCK = 4 << 20
_UNITS = {"": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


@dataclass
class Estimate:
    """What a spec builds: cells and synapses per component, and the bytes of each part.

    Attributes
    ----------
    cells : dict of str to int
        Cells per group.
    synapses : dict of str to int
        Synapses per connection (an upper bound where the arborization meets a group's edge
        or a probability thins it); a connection whose pattern cannot count is left out.
    parts : dict of (str, str) to int
        Bytes kept per ``("group" | "connection" | "rings" | "recording", name)``; the rings'
        name is the connection of the longest delay ("" if there is no delay).
    expansion : dict of str to int
        Bytes of each connection's expansion while it is built (one at a time).
    """

    cells: dict[str, int] = field(default_factory=dict)
    synapses: dict[str, int] = field(default_factory=dict)
    parts: dict[tuple[str, str], int] = field(default_factory=dict)
    expansion: dict[str, int] = field(default_factory=dict)
    depth: int = 1  # slots of the input rings: 1 + the longest delay

    @property
    def total(self) -> int:
        """Bytes of the whole build: what it keeps and its largest expansion."""
        return sum(self.parts.values()) + max(self.expansion.values(), default=0)

    def needs(self, kind: str, name: str) -> int:
        """Bytes one group or connection needs (a connection: with its expansion)."""
        return self.parts[(kind, name)] + (self.expansion.get(name, 0) if kind == "connection"
                                           else 0)


def format_bytes(n: float) -> str:
    """Return ``n`` bytes in binary units: ``"12 MiB"``, ``"1.4 GiB"``, ``"0 B"``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if n < 1024 or unit == "TiB":
            return f"{n:,.0f} {unit}" if unit in ("B", "TiB") or n >= 10 else f"{n:.1f} {unit}"
        n /= 1024
    raise AssertionError("unreachable")


def _count(n: int) -> str:
    """Return ``n`` with thousands separators, or as ``1.23e45`` from 10¹⁵ on."""
    if n < 10**15:
        return f"{n:,}"
    # an int: a file's sizes may be far beyond a float's range (and str()'s digit limit)
    exp = math.floor(math.log10(n))
    return f"{10 ** (math.log10(n) - exp):.2f}e{exp}"


def _gib(n: int) -> str:
    gib = n >> 30
    return f"{_count(gib)} GiB" if gib >= 10**9 else f"{n / (1 << 30):,.1f} GiB"


def _synapses(spec: SystemSpec, c: ConnectionSpec, topo: dict) -> tuple[int, int] | None:
    """Return (synapses, candidate cells) of one connection, or None if it cannot count."""
    pat, arb = c.component("pattern"), c.component("arborization")
    src, tgt = topo[c.source], topo[c.target]
    try:
        pairs = pat.cls.count(pat.params, src, tgt)
    except BuildError:
        return None  # the build reports it, at its place
    if pairs is None:
        return None
    home = tgt if getattr(arb.params, "direction", "RF") == "PF" else src
    per_pair = int(arb.cls.most_cells(arb.params, home, pat.cls.integral))
    share = arb.cls.kept(arb.params)
    n = pairs * min(per_pair, home.size)  # ints: the counts may be far beyond a float's range
    return (n if share >= 1.0 else n * round(share * 1000) // 1000), pairs * per_pair


def _delay_bound(c: ConnectionSpec) -> int:
    """Return the largest delay the connection's function can give: its largest parameter."""
    values = [v for v in c.component("delay").params.model_dump().values()
              if isinstance(v, (int, float)) and not isinstance(v, bool)]
    return int(min(1000, max([0.0] + [float(v) for v in values])) + 0.999999)


def estimate(spec: SystemSpec) -> Estimate:
    """Count the cells and synapses of a spec and estimate the memory of its build.

    Closed form: nothing is allocated in proportion to the sizes the file asks for.
    """
    est = Estimate()
    groups = spec.groups()
    topo = {}
    for name, g in groups.items():
        try:  # a rectangle lists no cells; a sparse one its own points
            topo[name] = topology_of(g)
        except BuildError as exc:
            raise BuildError(exc.message, *spec.at(g._path + ("topology",))) from None
        est.cells[name] = topo[name].size
        words = len(g.neuron_type.cls.all_states()) + 2
        est.parts[("group", name)] = est.cells[name] * words * _WORD
    deepest = ""
    for c in spec.connections:
        if c.source not in topo or c.target not in topo:
            continue
        counted = _synapses(spec, c, topo)
        if counted is None:
            continue
        n, candidates = counted
        est.synapses[c.name] = n
        words = _SYNAPSE_WORDS + len(c.component("synapse").cls.states)
        est.parts[("connection", c.name)] = n * words * _WORD
        est.expansion[c.name] = candidates * _CANDIDATE_BYTES
        if n and (slots := _delay_bound(c) + 1) > est.depth:
            est.depth, deepest = slots, c.name
    est.parts[("rings", deepest)] = 3 * est.depth * sum(est.cells.values()) * _WORD
    row = 0
    for name, states in spec.record.groups.items():
        row += est.cells.get(name, 0) * (1 if isinstance(states, str) else len(states))
    for name, states in spec.record.connections.items():
        row += est.synapses.get(name, 0) * (1 if isinstance(states, str) else len(states))
    if row:
        est.parts[("recording", "")] = 2 * max(_RECORD_BLOCK, row * _WORD)
    return est


def _parse_limit(text: str) -> int:
    m = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([KMGT]?)(?:i?B)?\s*", text, re.IGNORECASE)
    if not m:
        raise ConfigError(f"{LIMIT_ENV}={text!r}: expected bytes, e.g. 512M or 8G",
                          Location(f"<environment> {LIMIT_ENV}"))
    return int(float(m.group(1)) * _UNITS[m.group(2).upper()])


def available_memory() -> tuple[int | None, str]:
    """Return the bytes a build may use and where that figure comes from.

    ``NEUROSIM_MEMORY_LIMIT`` if set, else ``MemAvailable`` (capped by the cgroup's
    ``memory.max``); ``(None, ...)`` where neither can be read (no check then).
    """
    text = os.environ.get(LIMIT_ENV)
    if text is not None and text.strip():
        return _parse_limit(text), LIMIT_ENV
    found: list[int] = []
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                found.append(int(line.split()[1]) * 1024)
        cg = Path("/sys/fs/cgroup/memory.max")
        if cg.exists() and cg.read_text().strip().isdigit():
            found.append(int(cg.read_text()))
    except (OSError, ValueError):
        pass
    return (min(found), "available memory") if found else (None, "")


def check_fits(spec: SystemSpec, est: Estimate) -> None:
    """Refuse a spec whose build would not fit in the memory available.

    Raises
    ------
    BuildError
        At the YAML place of the largest group or connection (or the delay that makes the
        input rings the largest part), naming it, its count and both estimates in GiB, and how
        to change the limit.
    """
    _check_cycle(spec)
    limit, source = available_memory()
    if limit is None or est.total <= limit:
        return
    parts = [k for k in est.parts if k[0] in ("group", "connection") or k[0] == "rings" and k[1]]
    kind, name = max(parts, key=lambda k: est.needs(*k)) if parts else ("group", "")
    if kind == "rings":
        c = next(c for c in spec.connections if c.name == name)
        what = (f"the input rings of {_count(sum(est.cells.values()))} cells × {est.depth} "
                f"delay slots (connection '{name}' delays up to {est.depth - 1} ticks)")
        path = c._path + ("delay",)
    elif kind == "group":
        g = spec.groups()[name]
        what = f"group '{name}' of {_count(est.cells[name])} cells"
        path = g._path + ("shape",)
    else:
        c = next(c for c in spec.connections if c.name == name)
        what = f"connection '{name}' of {_count(est.synapses[name])} synapses"
        path = c._path
    raise BuildError(
        f"{what} need{'' if kind == 'rings' else 's'} ~{_gib(est.needs(kind, name))}; the "
        f"system needs ~{_gib(est.total)} "
        f"in all, more than the {_gib(limit)} of {source} (set {LIMIT_ENV} to change the "
        "limit)", *spec.at(path))


def _check_cycle(spec: SystemSpec) -> None:
    """Refuse a schedule cycle (the lcm of the processes' ``every``) beyond :data:`CYCLE_LIMIT`.

    The schedule lists and checks the operations of every tick of the cycle (about 2 ms per
    tick), so ``every: 10000000`` or a few large primes would build for hours.
    """
    cycle = schedule_cycle(spec)
    if cycle <= CYCLE_LIMIT:
        return
    name = max(spec.processes, key=lambda p: spec.processes[p].every)
    everies = ", ".join(_count(p.every) for p in spec.processes.values())
    raise BuildError(f"the processes' every ({everies}) give a schedule cycle of {_count(cycle)} "
                     f"ticks; "
                     f"at most {CYCLE_LIMIT:,} (the schedule is built for each tick of the cycle)",
                     *spec.at(("processes", name, "every")))
