"""Modules bound to groups: their port arrays are views of the pool and of ``modout``.

Module output ports are views of ``modout`` (N,) at their target group's cells (a second port
feeding the same group gets its own array), added to ``exc_in`` with the ring
(docs/design.md §2).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ..errors import BuildError, ConfigError
from ..modules import Module, ModuleContext
from ..seeding import stream
from ..spec.schema import SystemSpec
from ..types.registry import did_you_mean
from .layout import Group


@dataclass
class BoundModule:
    """A module instance with its port arrays bound to groups."""

    process: str
    module: Module
    ctx: ModuleContext
    inputs: dict[str, np.ndarray]
    outputs: dict[str, np.ndarray]
    every: int
    offset: int
    sources: dict[str, str] = field(default_factory=dict)  # input port -> group it reads
    targets: dict[str, str] = field(default_factory=dict)  # output port -> group it feeds


def build_modules(spec: SystemSpec, groups: dict[str, Group], modout: np.ndarray,
                  seed: int) -> dict[str, BoundModule]:
    """Instantiate every process's module and bind its ports to the groups' arrays."""
    out = {}
    for pname, proc in sorted(spec.processes.items()):
        m = proc.module
        if m is None:
            continue
        comp = m._module
        assert comp is not None  # the spec resolves every module's type
        ctx = ModuleContext(name=pname, dt=spec.dt, rng=stream(seed, "module", pname),
                            seed=seed)
        base = ("processes", pname, "module")
        try:
            module = comp.cls(comp.params, ctx)
        except ConfigError as exc:
            raise ConfigError(exc.message, exc.location or spec.where(base + ("params",)),
                              exc.key or ".".join(base + ("params",))) from None
        inputs: dict[str, np.ndarray] = {}
        outputs: dict[str, np.ndarray] = {}
        for side, ports, arrays in (("inputs", module.inputs, inputs),
                                    ("outputs", module.outputs, outputs)):
            binding = getattr(m, side)
            for port, gname in binding.items():
                path = base + (side, port)
                if port not in ports:
                    raise BuildError(
                        f"module '{comp.type}' has no {side[:-1]} port '{port}'"
                        f"{did_you_mean(port, ports)}; ports: {', '.join(ports) or 'none'}",
                        *spec.at(path, key=True))
                g = groups[gname]
                if ports[port].size != g.size:
                    raise BuildError(
                        f"port '{port}' of module '{comp.type}' has {ports[port].size} cells but "
                        f"group '{gname}' has {g.size}", *spec.at(path))
            for port, p in ports.items():
                if port not in binding:
                    arrays[port] = np.zeros(p.size)
                elif side == "inputs":
                    arrays[port] = groups[binding[port]].states["act"]
                else:
                    g = groups[binding[port]]
                    # the first port feeding a group writes straight into modout, so the
                    # group reads all its module input with the ring in one add per tick
                    arrays[port] = modout[g.cells] if not g.module_inputs else np.zeros(p.size)
                    g.module_inputs.append(arrays[port])
        out[pname] = BoundModule(pname, module, ctx, inputs, outputs, proc.every, proc.offset,
                                 dict(m.inputs), dict(m.outputs))
    peers = MappingProxyType({name: bm.module for name, bm in out.items()})
    for bm in out.values():
        bm.ctx.peers = peers
    return out

