r"""``synthant.route_noise``: Ornstein–Uhlenbeck noise on the commanded heading (model.md §1.6).

Route variability belongs to the steering, not to the memory: this module only publishes the
noise angle n(t) as ``[cos n, sin n]``, and the steering circuit (``contextual.yaml``) turns the
memory and vector targets by it before they reach the motor. A target code
h_j = D cos(φ_T − φ_j) turned by n is h'_j = cos n · h_j − sin n · h_(j+N/4) (cell j + N/4 is a
quarter turn on: D sin(φ_T − φ_j)), two products and a difference.

The noise is the exact discretisation of the OU process,
``n ← n·e^(−dt/τ) + σ·sqrt(1 − e^(−2 dt/τ))·ξ``, ξ ~ N(0, 1) (stationary s.d. σ), restarted at
0 every episode, with σ = ``training_sigma_deg`` in the first ``training_runs`` runs and
``sigma_deg`` after them, so that each training run visits a subset of the landmarks.
Its draws come from the module's own stream (``ctx.stream("noise")``).

Ports: ``heading_noise`` (output, 2) = ``[cos n, sin n]``. Recorded: ``heading_noise`` (1,),
n in rad.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import NonNegativeFloat, NonNegativeInt, PositiveFloat

from neurosim.plugin import MODULES, ExportHints, Module, ModuleContext, Params, Port, Trace

from ..export import route_noise_hints

_BLOCK = 256  # draws per Generator call (a call costs as much as a draw)


class RouteNoiseParams(Params):
    """Parameters of ``synthant.route_noise``.

    Attributes
    ----------
    sigma_deg : float
        Stationary s.d. σ (deg), 10 (a mild meander).
    tau : float
        Correlation time τ (s), 3.
    training_sigma_deg : float
        σ in the first ``training_runs`` runs: 50 in experiment (a) (docs/model.md §10.2).
    training_runs : int
        Number of training runs with ``training_sigma_deg`` (0: none).
    """

    sigma_deg: NonNegativeFloat = 10.0
    tau: PositiveFloat = 3.0
    training_sigma_deg: NonNegativeFloat = 50.0
    training_runs: NonNegativeInt = 0


@MODULES.register("synthant.route_noise")
class RouteNoise(Module):
    """OU heading noise as ``[cos n, sin n]`` (see the module docstring).

    Parameters
    ----------
    params : RouteNoiseParams
        Validated parameters.
    ctx : ModuleContext
        ``dt``, the ``noise`` stream, the episode.
    """

    Params = RouteNoiseParams
    params: RouteNoiseParams

    def __init__(self, params: RouteNoiseParams, ctx: ModuleContext):
        super().__init__(params, ctx)
        self.inputs: dict[str, Port] = {}
        self.outputs = {"heading_noise": Port(2, "[cos n, sin n] of the OU heading noise n")}
        self._rng = ctx.stream("noise")
        self._draws = np.zeros(_BLOCK)
        self._block: list[float] = []  # the draws as Python floats, read one per tick
        self._i = _BLOCK
        self._a = math.exp(-ctx.dt / params.tau)  # the OU step's decay, fixed by dt and tau
        self._sigma = 0.0
        self._gain = 0.0  # sigma * sqrt(1 - a^2), set with sigma
        self._n = 0.0  # n, also in ``noise`` (the recordable)
        self.noise = np.zeros(1)

    def init(self, outputs: dict[str, np.ndarray]) -> None:
        """Write n = 0."""
        self._write(outputs)

    def on_episode_start(self, index: int) -> None:
        """Restart n at 0 with the σ of run ``index + 1``."""
        p = self.params
        self._set_sigma(math.radians(p.training_sigma_deg if index < p.training_runs
                                     else p.sigma_deg))
        self._n = self.noise[0] = 0.0

    def _set_sigma(self, sigma: float) -> None:
        self._sigma = sigma
        self._gain = sigma * math.sqrt(1.0 - self._a * self._a)

    def step(self, inputs: dict[str, np.ndarray], outputs: dict[str, np.ndarray]) -> None:
        """One exact OU step of n; write ``[cos n, sin n]``."""
        if self._sigma > 0.0:
            if self._i == _BLOCK:
                self._draws = self._rng.standard_normal(_BLOCK)
                self._block = self._draws.tolist()
                self._i = 0
            # n·a + (σ·sqrt(1 − a²))·ξ, the products in the order of the formula
            self._n = self._n * self._a + self._gain * self._block[self._i]
            self.noise[0] = self._n
            self._i += 1
        self._write(outputs)

    def _write(self, outputs: dict[str, np.ndarray]) -> None:
        out = outputs.get("heading_noise")
        if out is not None:
            n = self._n
            out[0], out[1] = math.cos(n), math.sin(n)

    def recordables(self) -> dict[str, np.ndarray]:
        """``heading_noise``: n (rad)."""
        return {"heading_noise": self.noise}

    @classmethod
    def export_hints(cls, trace: Trace, name: str) -> ExportHints:
        """Give the heading noise's unit (:mod:`synthant.export`)."""
        return route_noise_hints(trace, name)

    def get_state(self) -> dict[str, Any]:
        """Snapshot: the stream, the drawn block and n."""
        return {"rng": self._rng.bit_generator.state, "draws": self._draws.copy(),
                "i": self._i, "sigma": self._sigma, "noise": float(self.noise[0])}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a :meth:`get_state` snapshot."""
        self._rng.bit_generator.state = state["rng"]
        self._draws = np.array(state["draws"])
        self._block = self._draws.tolist()
        self._i = int(state["i"])
        self._set_sigma(float(state["sigma"]))
        self._n = self.noise[0] = float(state["noise"])
