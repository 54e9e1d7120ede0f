"""Group-side operations: input reads, group updates, stimuli and the NaN guard."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..build.layout import INPUT_STATES, Batch
from ..errors import SimulationError
from .base import Operation, Ticks, port, ring

if TYPE_CHECKING:
    from ..build import Built


def _received(built: Built) -> np.ndarray:
    """Return the (3, N) mask of the input kinds any connection (or, for exc, module) feeds."""
    recv = np.zeros((3, built.n_cells), dtype=bool)
    for c in built.connections.values():
        if c.n:
            recv[c.kind, c.target.cells] = True
    for g in built.groups.values():
        if g.module_inputs:
            recv[0, g.cells] = True
    return recv


def _box(recv: np.ndarray, lo: int, hi: int) -> tuple[slice, slice] | None:
    """Return (kinds, cells) of the smallest box of ``recv[:, lo:hi]`` holding every True."""
    sub = recv[:, lo:hi]
    kinds, cells = np.flatnonzero(sub.any(axis=1)), np.flatnonzero(sub.any(axis=0))
    if not len(kinds):
        return None
    return (slice(int(kinds[0]), int(kinds[-1]) + 1),
            slice(lo + int(cells[0]), lo + int(cells[-1]) + 1))


@dataclass(frozen=True)
class InputPlan:
    """What ReadInputs does at one cycle position, as cell ranges of the (3, N) layout.

    Attributes
    ----------
    copies : tuple of (kinds, cells)
        Boxes of ``inputs[kinds, cells] = ring[t mod R][kinds, cells]``.
    clear : (kinds, cells) or None
        The box of every ring slot that anything writes; cleared at its tick.
    adds : tuple of (start, stop)
        ``exc_in[start:stop] += modout[start:stop]`` (module outputs into their groups).
    extra : tuple of (start, stop, array)
        ``exc_in[start:stop] += array``: a second module port into one group.
    groups : tuple of Group
        The due groups.
    """

    copies: tuple[tuple[slice, slice], ...]
    clear: tuple[slice, slice] | None
    adds: tuple[tuple[int, int], ...]
    extra: tuple[tuple[int, int, np.ndarray], ...]
    groups: tuple[Any, ...]


def input_plan(built: Built, due: Sequence[Batch]) -> InputPlan:
    """Return what ReadInputs does for the batches ``due`` at one cycle position.

    A copy covers one contiguous run of due cells (batches of one schedule are adjacent), cut
    down to the box of kinds and cells that anything feeds: the rest of the ring is never
    written, and input kinds a group does not receive stay 0 (IQR), so a large group without
    inputs costs nothing.
    """
    recv = _received(built)
    runs: list[list[int]] = []
    for b in sorted(due, key=lambda b: b.cells.start):
        if runs and runs[-1][1] == b.cells.start:
            runs[-1][1] = b.cells.stop
        else:
            runs.append([b.cells.start, b.cells.stop])
    copies = tuple(box for lo, hi in runs if (box := _box(recv, lo, hi)) is not None)
    groups = tuple(g for b in due for g in b.groups)
    fed = [g for g in groups if g.module_inputs]
    adds: list[tuple[int, int]] = []
    for lo, hi in runs:
        inside = [g for g in fed if lo <= g.cells.start < hi]
        if inside:
            # One add over the span of the fed groups; the cells between them add modout's
            # +0.0, which leaves every ring value unchanged (a ring slot, cleared to +0.0 and
            # summed into, never holds -0.0).
            adds.append((min(g.cells.start for g in inside), max(g.cells.stop for g in inside)))
    # a second module port into the same group: IQR sums all module outputs
    extra = tuple((g.cells.start, g.cells.stop, m) for g in fed for m in g.module_inputs[1:])
    return InputPlan(copies, _box(recv, 0, built.n_cells), tuple(adds), extra, groups)


def read_inputs(built: Built, due: Sequence[Batch]) -> Operation:
    """ReadInputs: the due groups take this tick's ring slot as their inputs; the slot is cleared.

    Parameters
    ----------
    built : Built
        The arrays.
    due : sequence of Batch
        The batches due at the ticks this operation runs at (one cycle position).

    Returns
    -------
    Operation
        Its step copies slot t mod R into ``exc_in``/``inh_in``/``mod_in`` of the due cells,
        clears the slot for *all* cells (inputs reaching a group that is not due are dropped)
        and adds the module outputs to ``exc_in``, as :func:`input_plan` lays out.
    """
    rings, inputs, modout = built.rings, built.inputs, built.modout
    depth = rings.shape[0]
    exc = inputs[0]
    plan = input_plan(built, due)
    copies = tuple((inputs[k, c], tuple(rings[s, k, c] for s in range(depth)))
                   for k, c in plan.copies)
    whole = plan.clear
    clears = tuple(() if whole is None else (rings[s, whole[0], whole[1]],) for s in range(depth))
    pairs_adds = tuple([(exc[a:z], modout[a:z]) for a, z in plan.adds]
                       + [(exc[a:z], m) for a, z, m in plan.extra])

    if depth == 1:
        pairs = tuple((dst, src[0]) for dst, src in copies)
        clear = clears[0]

        def step(t: int) -> None:
            for dst, src in pairs:
                np.copyto(dst, src)
            for slot in clear:
                slot.fill(0.0)
            for dst, m in pairs_adds:
                np.add(dst, m, out=dst)
    else:
        def step(t: int) -> None:
            k = t % depth
            for dst, src in copies:
                np.copyto(dst, src[k])
            for slot in clears[k]:
                slot.fill(0.0)
            for dst, m in pairs_adds:
                np.add(dst, m, out=dst)

    groups = plan.groups
    n = len(groups)
    name = f"ReadInputs({n} group{'s' * (n != 1)})" if n else "ClearInputs"
    feeders = {g.name: [port(bm.process, p) for bm in built.modules.values()
                        for p, tg in bm.targets.items() if tg == g.name] for g in groups}
    reads = {ring(g.name) for g in groups} | {p for g in groups for p in feeders[g.name]}
    return Operation(name, "inputs", step, frozenset(reads),
                     frozenset({f"{g.name}.{s}" for g in groups for s in INPUT_STATES}
                               | {ring(g) for g in built.groups}), what=("inputs", plan))


def integrate_batch(b: Batch) -> Operation:
    """IntegrateGroup(s): the neuron type's update over all cells of a batch in one call.

    The inputs were summed by :func:`read_inputs` (docs/design.md §3). A batch of several
    groups has identical scalar parameters and draws no random numbers, so one ``make_step``
    over the concatenated cells computes exactly what one call per group would.
    """
    neuron = b.neuron
    update = neuron.cls.make_step(neuron.params, b.states, b.rng)
    names = [g.name for g in b.groups]
    if len(names) == 1:
        name = f"IntegrateGroup({names[0]})"
        label = names[0]

        def step(t: int) -> None:
            try:  # costs nothing until something raises
                update()
            except SimulationError as exc:
                raise SimulationError(f"group '{label}': {exc}") from None
    else:
        name = f"IntegrateGroups({neuron.type}: {', '.join(names)})"

        def step(t: int) -> None:
            try:
                update()
            except SimulationError as exc:
                _raise_in_member(b, exc)

    reads = {f"{g.name}.{s}" for g in b.groups for s in g.states}
    writes = {f"{g.name}.{s}" for g in b.groups for s in g.states if s not in INPUT_STATES}
    return Operation(name, "groups", step, frozenset(reads), frozenset(writes),
                     sources=tuple(g.spec._path for g in b.groups), what=("batch", b))


def _raise_in_member(b: Batch, exc: SimulationError) -> None:
    """Re-run a failed batch update group by group, so the error names the group and its cell.

    The built-in types check before they write (a failing tick leaves the states as they
    were), so the group that raises again is the one whose cells caused the error.
    """
    for g in b.groups:
        single = b.neuron.cls.make_step(b.neuron.params, g.states, g.rng)
        try:
            single()
        except SimulationError as inner:
            raise SimulationError(f"group '{g.name}': {inner}") from None
    names = ", ".join(g.name for g in b.groups)
    raise SimulationError(f"groups {names}: {exc}") from None


def apply_stimulus(built: Built, i: int) -> Operation:
    """ApplyStimulus: IQR state manipulation of ``act`` right after the group update.

    A clamp assigns ``act`` (two clamps of one group active at one tick are a build error);
    add and multiply accumulate into it, in the order the stimuli are written.
    """
    s = built.spec.stimuli[i]
    act = built.groups[s.group].states["act"]
    values = np.broadcast_to(np.asarray(s.values, dtype=np.float64).ravel(), act.shape).copy()
    first, last, every = s.from_tick, s.to_tick, s.every
    mode = s.mode

    def active(t: int) -> bool:
        return t >= first and (last is None or t <= last) and (t - first) % every == 0

    if mode == "clamp":
        def step(t: int) -> None:
            if active(t):
                act[:] = values
    elif mode == "add":
        def step(t: int) -> None:
            if active(t):
                np.add(act, values, out=act)
    else:
        def step(t: int) -> None:
            if active(t):
                np.multiply(act, values, out=act)
    state = frozenset({f"{s.group}.act"})
    assigns = mode == "clamp"
    return Operation(f"ApplyStimulus({s.group}, {mode})", "stimuli", step,
                     frozenset() if assigns else state, state if assigns else frozenset(),
                     frozenset() if assigns else state, sources=(("stimuli", i),),
                     ticks=Ticks(first, last, every), what=("stimulus", i))


def check_finite(built: Built) -> Operation:
    """CheckFinite: the NaN guard, one sum over the whole pool (a non-finite value poisons it)."""
    pool = built.pool
    groups = tuple(built.groups.values())

    def step(t: int) -> None:
        if not math.isfinite(pool.sum()):
            raise_nonfinite(groups, t)

    reads = frozenset(f"{g.name}.{s}" for g in groups for s in g.states)
    return Operation("CheckFinite(all group states)", "guard", step, reads,
                     what=("guard", None))


def raise_nonfinite(groups: Sequence[Any], t: int) -> None:
    """Raise the NaN guard's error: the first non-finite value, or the overflowing sum."""
    for g in groups:
        for name, arr in g.states.items():
            bad = ~np.isfinite(arr)
            if bad.any():
                cell = int(np.flatnonzero(bad)[0])
                raise SimulationError(
                    f"non-finite value ({arr[cell]}) in group '{g.name}', state '{name}', "
                    f"cell {cell}, at tick {t}")
    # the sum overflowed although every value is finite: values beyond ~1e308/N
    raise SimulationError(
        f"state values overflow (sum of all states is not finite) at tick {t}")
