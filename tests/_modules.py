"""Small modules used by the engine tests (registered on import)."""

import numpy as np
from pydantic import Field

from neurosim.modules import Module, Port
from neurosim.types.base import Params
from neurosim.types.registry import MODULES


@MODULES.register("test.echo")
class Echo(Module):
    """Copies its input port to its output port, scaled; ends an episode every ``period`` ticks."""

    class Params(Params):
        size: int = Field(2, ge=1)
        gain: float = 1.0
        period: int | None = None
        nan_at: int | None = None

    def __init__(self, params, ctx):
        super().__init__(params, ctx)
        self.inputs = {"x": Port(params.size)}
        self.outputs = {"y": Port(params.size)}
        self.started: list[int] = []
        self.counter = np.zeros(1)
        self.noise = np.zeros(params.size)

    def on_episode_start(self, index):
        self.started.append(index)
        self.ctx.emit("start", index=index)

    def step(self, inputs, outputs):
        self.counter += 1
        self.noise[:] = self.ctx.rng.random(self.params.size)
        outputs["y"][:] = self.params.gain * inputs["x"]
        if self.params.nan_at is not None and self.ctx.tick == self.params.nan_at:
            outputs["y"][0] = np.nan
        if self.params.period and (self.ctx.tick + 1) % self.params.period == 0:
            self.ctx.end_episode("goal")

    def on_episode_end(self, index, outcome):
        return {"count": self.counter.copy()}

    def recordables(self):
        return {"counter": self.counter, "noise": self.noise}

    def episode_recordables(self):
        return {"count": (1,)}

    def trace_attrs(self):
        return {"size": [3.0, 3.0]}
