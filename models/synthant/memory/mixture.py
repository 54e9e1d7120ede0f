r"""The memory answer of eqs. 1-10: a mixture of path components on the (γ, ψ) grid (model.md §2).

Each component is one path vector V_i = [γ_i, ψ_i] with a weight (eq. 10) and the variances
f1(r_i), f2(r_i) of eqs. 7-8; :func:`mixture_density` evaluates the mixture on an
:class:`AnswerGrid` and :func:`answer_from` reads out its mode, mean and dominant component.
The memory (:mod:`synthant.memory.store`) builds the components from its sequences; the paper
analyses build them from their own vectors.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .params import MemoryParams

_LOG_2PI = math.log(2.0 * math.pi)


@dataclass(frozen=True)
class Component:
    """One mixture component: a path V_i = [γ_i, ψ_i] with its weight and variances."""

    gamma: float
    psi: float
    weight: float  # normalized, Σ = 1
    var_gamma: float
    var_psi: float
    r: float
    t_ret: float
    uid: int = -1
    index: int = -1
    goal_uid: int = -1
    goal_index: int = -1
    through_nest: bool = False
    vector: np.ndarray = field(default_factory=lambda: np.zeros(2))

    @property
    def peak(self) -> float:
        """Peak height w/(2π σ_γ σ_ψ) (the readout's h_L, §4.1)."""
        return self.weight / (2.0 * math.pi * math.sqrt(self.var_gamma * self.var_psi))


@dataclass(frozen=True)
class AnswerGrid:
    """The (angle, distance) grid of the memory answer; density[i, k] is at (gamma[i], psi[k])."""

    gamma: np.ndarray
    psi: np.ndarray

    @classmethod
    def from_params(cls, p: MemoryParams) -> AnswerGrid:
        """Grid of docs/model.md §2.4: γ every 1° in [0, 2π), ψ every 0.01·D in [0, D]."""
        n_a = max(1, round(360.0 / p.angle_step_deg))
        step = p.distance_step * p.diagonal
        n_d = int(math.floor(p.distance_max / p.distance_step + 1e-9)) + 1
        return cls(2.0 * np.pi * np.arange(n_a) / n_a, step * np.arange(n_d))


@dataclass(frozen=True)
class MemoryAnswer:
    """The memory answer of eqs. 1-10 and what MEMORY_GUIDED needs from it.

    Attributes
    ----------
    density : (n_angle, n_distance) ndarray
        The mixture on the grid, normalized to sum 1 (None if there are no components).
    mode : (float, float)
        Grid mode (γ*, ψ*).
    mean : (float, float)
        Circular mean of γ and mean of ψ under the grid density.
    components : tuple of Component
    dominant : int
        Index of the component with the highest peak (weight × density).
    next_identity : int or None
        Next landmark on the dominant path (None if the next segment is the goal, or for a
        path through the nest, which is a shortcut that visits no stored landmark).
    next_position : (2,) ndarray or None
        Its expected position P.
    """

    grid: AnswerGrid
    density: np.ndarray | None
    mode: tuple[float, float] | None
    mean: tuple[float, float] | None
    components: tuple[Component, ...]
    dominant: int | None
    next_identity: int | None
    next_position: np.ndarray | None



def variances(r: float, p: MemoryParams) -> tuple[float, float]:
    r"""Return (f1(r), f2(r)) = (a1·e^{k1·r}, a2·e^{k2·r}), the variances of eqs. 7-8."""
    return p.a1 * math.exp(p.k1 * r), p.a2_value * math.exp(p.k2 * r)


def mixture_density(components: Sequence[Component], grid: AnswerGrid) -> np.ndarray:
    r"""Evaluate eq. 10 on the grid, normalized to sum 1.

    Notes
    -----
    P(γ, ψ) ∝ Σ_i w_i · N(wrap(γ − γ_i); 0, f1(r_i)) · N⁺(ψ; ψ_i, f2(r_i)), with N⁺ the normal
    truncated to ψ ≥ 0 and renormalized (divided by Φ(ψ_i/σ_ψ)), and the constant of eqs. 4/9
    dropped. Computed in log space (log-sum-exp) so that no memory contents underflow to an
    all-zero grid.
    """
    if not components:
        raise ValueError("mixture of no components")
    from scipy.special import log_ndtr, logsumexp

    logs = []
    for c in components:
        dg = (grid.gamma - c.gamma + np.pi) % (2.0 * np.pi) - np.pi
        lg = -0.5 * dg * dg / c.var_gamma - 0.5 * (_LOG_2PI + math.log(c.var_gamma))
        sd = math.sqrt(c.var_psi)
        lp = (-0.5 * ((grid.psi - c.psi) / sd) ** 2 - 0.5 * (_LOG_2PI + math.log(c.var_psi))
              - float(log_ndtr(c.psi / sd)))
        logs.append(math.log(c.weight) + lg[:, None] + lp[None, :])
    lm = logsumexp(np.stack(logs), axis=0)
    lm -= lm.max()
    dens = np.exp(lm)
    return dens / dens.sum()


def components_from(vectors: Sequence, rs: Sequence[float], t_rets: Sequence[float],
                    p: MemoryParams, extra_weights: Sequence[float] | None = None,
                    **meta_lists: Sequence[Any]) -> list[Component]:
    """Build components from path vectors (2-vectors), reliabilities and retention times.

    Weights are t_i/t_tot (eq. 10), times ``extra_weights`` if given (``path_weight = mean_r``),
    renormalized; if all are zero the components weigh equally.
    """
    t = np.asarray(t_rets, dtype=float)
    w = np.maximum(t, 0.0)
    if extra_weights is not None:
        w = w * np.maximum(np.asarray(extra_weights, dtype=float), 0.0)
    w = w / w.sum() if w.sum() > 0 else np.full(len(w), 1.0 / max(1, len(w)))
    out = []
    for i, (v, r) in enumerate(zip(vectors, rs, strict=True)):
        v = np.asarray(v, dtype=float)
        vg, vp = variances(float(r), p)
        meta = {k: vals[i] for k, vals in meta_lists.items()}
        out.append(Component(gamma=math.atan2(v[1], v[0]) % (2.0 * math.pi),
                             psi=float(np.hypot(v[0], v[1])), weight=float(w[i]), var_gamma=vg,
                             var_psi=vp, r=float(r), t_ret=float(t[i]), vector=v.copy(), **meta))
    return out


def answer_from(components: Sequence[Component], grid: AnswerGrid) -> MemoryAnswer:
    """Evaluate the mixture and read out mode, mean and the dominant component."""
    if not components:
        return MemoryAnswer(grid, None, None, None, (), None, None, None)
    dens = mixture_density(components, grid)
    i, k = np.unravel_index(int(np.argmax(dens)), dens.shape)
    pa = dens.sum(axis=1)
    mean_g = math.atan2(float(pa @ np.sin(grid.gamma)), float(pa @ np.cos(grid.gamma)))
    mean_p = float(dens.sum(axis=0) @ grid.psi)
    dom = int(np.argmax([c.peak for c in components]))
    return MemoryAnswer(grid, dens, (float(grid.gamma[i]), float(grid.psi[k])),
                        (mean_g % (2.0 * math.pi), mean_p), tuple(components), dom, None, None)


def sample_distance(components: Sequence[Component], n: int,
                    rng: np.random.Generator) -> np.ndarray:
    """Draw n distances ψ from the mixture (truncated normals), for the §4.1 secondary skewness."""
    from scipy.stats import truncnorm

    w = np.array([c.weight for c in components])
    idx = rng.choice(len(components), size=n, p=w / w.sum())
    out = np.empty(n)
    for i, c in enumerate(components):
        m = idx == i
        if m.any():
            sd = math.sqrt(c.var_psi)
            out[m] = truncnorm.rvs(-c.psi / sd, np.inf, loc=c.psi, scale=sd, size=int(m.sum()),
                                   random_state=rng)
    return out

