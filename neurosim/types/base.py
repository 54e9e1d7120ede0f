"""Base classes of the registered types: a pydantic parameter model plus a vectorised step.

Each neuron or synapse type is a small class holding its parameter model (IQR defaults, the real
ranges enforced) and a ``make_step`` that binds arrays once and returns a closure for the hot
loop (Nengo style): the closure touches arrays only.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import Annotated, Any, ClassVar, TypeVar

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError

from ..errors import BuildError

Step = Callable[[], None]


def check_vectors(arrays: Iterable[tuple[str, np.ndarray]], what: str, unit: str) -> int:
    """Check that the named arrays are 1-D float64 of one length; return that length (0 if none).

    Run once at bind time: the step closures write with ``out=``, and a wrong dtype or shape
    would silently cast or broadcast. Messages read "{what} 'NAME' has K {unit}, expected N".
    """
    n = None
    for name, a in arrays:
        if not isinstance(a, np.ndarray) or a.ndim != 1 or a.dtype != np.float64:
            raise ValueError(f"{what} '{name}' must be a 1-D float64 array")
        if n is None:
            n = a.shape[0]
        elif a.shape[0] != n:
            raise ValueError(f"{what} '{name}' has {a.shape[0]} {unit}, expected {n}")
    return 0 if n is None else n


def _not_bool(value: object) -> object:
    # pydantic's lax float accepts True/False as 1.0/0.0; in a system file that is always a
    # typo (e.g. ``threshold: yes``), so reject it before coercion.
    if isinstance(value, bool):
        raise ValueError("expected a number, got a boolean")
    return value


#: A finite real number for parameter fields (ints accepted, booleans, inf and NaN rejected).
Real = Annotated[float, BeforeValidator(_not_bool), Field(allow_inf_nan=False)]


class Params(BaseModel):
    """Parameters of a type: unknown keys are errors, values are immutable after validation."""

    model_config = ConfigDict(extra="forbid", frozen=True)


#: ``Params`` for signatures inside the type classes, where the name is the class attribute
_Params = Params

P = TypeVar("P", bound=BaseModel)


def coerce_params(model: type[P], params: Any, what: str) -> P:
    """Return ``params`` as a ``model`` instance, for the build functions called from Python.

    Parameters
    ----------
    model : type
        The parameter model.
    params : model instance, mapping, other pydantic model or None
        An instance is returned as is; a mapping, another model's fields or None (the
        defaults) are validated.
    what : str
        The component the parameters are for (e.g. ``"pattern 'mapped'"``), named in errors.

    Raises
    ------
    neurosim.errors.BuildError
        If ``params`` is not a mapping or fails validation (every field error, with its input).
    """
    if isinstance(params, model):
        return params
    data = {} if params is None else params
    if isinstance(data, BaseModel):
        data = data.model_dump()
    if not isinstance(data, Mapping):
        raise BuildError(f"{what}: parameters must be a mapping")
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        msgs = "; ".join(
            f"{'.'.join(str(x) for x in e['loc']) or '(top)'}: {e['msg']} (got {e['input']!r})"
            for e in exc.errors()
        )
        raise BuildError(f"{what}: {msgs}") from None


class NeuronType:
    """A neuron type: states over all cells of a group and one vectorised update.

    The group operation first writes the summed raw inputs into the states ``exc_in``, ``inh_in``
    and ``mod_in`` (iqr.md §2.0), then calls the step; types with gains overwrite ``exc_in`` and
    ``inh_in`` with the gained values, as IQR does. ``act`` is the output state.
    """

    type_name: ClassVar[str]
    Params: ClassVar[type[Params]] = Params
    #: states beyond the inputs, in recording order; must contain ``act``
    states: ClassVar[tuple[str, ...]] = ("act",)
    #: states that synapses of incoming connections may read as feedback
    feedback: ClassVar[tuple[str, ...]] = ("act",)
    #: whether the step draws random numbers (a per-group stream is passed)
    uses_rng: ClassVar[bool] = False
    #: whether each cell's update depends only on that cell: groups of such a type with equal
    #: parameters are updated together in one call; a type that mixes cells (a normalisation
    #: over its group, say) sets this to False
    elementwise: ClassVar[bool] = True

    @classmethod
    def all_states(cls) -> tuple[str, ...]:
        """Input states followed by the type's own states."""
        return ("exc_in", "inh_in", "mod_in") + tuple(s for s in cls.states if s not in (
            "exc_in", "inh_in", "mod_in"))

    @staticmethod
    def make_step(p: _Params, s: dict[str, np.ndarray], rng: np.random.Generator) -> Step:
        """Bind the group's state arrays and return the in-place update closure.

        Parameters
        ----------
        p : Params
            The type's validated parameters.
        s : dict of str to numpy.ndarray
            Every state of :meth:`all_states`, each an (N,) float64 array.
        rng : numpy.random.Generator
            The group's stream (types with ``uses_rng``; e.g. only when ``p.probability < 1``).

        Returns
        -------
        callable
            ``step()``, updating the states in place once per tick.
        """
        raise NotImplementedError

    @classmethod
    def check(cls, p: _Params) -> str | None:
        """Return a message if the parameters are inconsistent (beyond single-field ranges)."""
        return None


class SynapseType:
    """A synapse type: per-synapse states and the output o_s of each synapse.

    ``linear`` types have o_s = w_s·x_s with constant w_s, and are compiled to sparse matrices
    (one per delay); the others get a per-synapse step over gathered arrays.
    """

    type_name: ClassVar[str]
    Params: ClassVar[type[Params]] = Params
    #: per-synapse states (recordable), e.g. ``("weight",)``
    states: ClassVar[tuple[str, ...]] = ()
    #: feedback inputs → the post-synaptic state each reads by default (IQR XRef)
    feedback: ClassVar[dict[str, str]] = {}
    linear: ClassVar[bool] = False

    @staticmethod
    def initial_weight(p: _Params) -> float:
        """Return the weight every synapse starts with when no explicit ``weights:`` are given."""
        return 0.0

    @classmethod
    def check(cls, p: _Params) -> str | None:
        """Return a message if the parameters are inconsistent (beyond single-field ranges)."""
        return None

    @staticmethod
    def make_step(
        p: _Params,
        x: np.ndarray,
        y: dict[str, np.ndarray],
        s: dict[str, np.ndarray],
        out: np.ndarray,
    ) -> Step:
        """Bind the connection's arrays and return the closure writing o_s into ``out``.

        All arrays are bound once; the connection operation refills ``x`` and ``y`` in place
        before each call.

        Parameters
        ----------
        p : Params
            The type's validated parameters.
        x : numpy.ndarray
            (n_syn,) pre-synaptic ``act`` per synapse.
        y : dict of str to numpy.ndarray
            Every feedback input of :attr:`feedback`, each (n_syn,): the bound post-synaptic
            state read at the synapse's delay.
        s : dict of str to numpy.ndarray
            Every per-synapse state of :attr:`states`, each (n_syn,), updated in place.
        out : numpy.ndarray
            (n_syn,) output o_s, written in place.

        Returns
        -------
        callable
            ``step()``, run once per tick.
        """
        raise NotImplementedError
