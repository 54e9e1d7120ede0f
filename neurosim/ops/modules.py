"""Module operations: a due module steps on its input groups and writes its ports."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .base import Operation, port

if TYPE_CHECKING:
    from ..build.modules import BoundModule


def step_module(bm: BoundModule) -> Operation:
    """StepModule: a due module reads its input groups' ``act`` and writes its output ports."""
    module, ctx, inputs, outputs = bm.module, bm.ctx, bm.inputs, bm.outputs

    def step(t: int) -> None:
        ctx.tick = t
        module.step(inputs, outputs)  # looked up per call: a wrapped step (a profiler) is seen

    own = f"module({bm.process})"
    return Operation(f"StepModule({bm.process}: {module.type_name})", "modules", step,
                     frozenset({f"{g}.act" for g in bm.sources.values()} | {own}),
                     frozenset({port(bm.process, p) for p in outputs} | {own}),
                     sources=(("processes", bm.process, "module"),))
