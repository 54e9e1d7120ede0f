"""Registries of named types: the only way a YAML ``type:`` name becomes code.

Built-in types register at import; third-party types come in through the entry-point group
``neurosim.plugins`` (see :mod:`neurosim.plugins`).
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterable
from typing import Generic, TypeVar

from ..errors import ConfigError, Location

T = TypeVar("T")


def did_you_mean(name: object, known: Iterable[object]) -> str:
    """Return ``" (did you mean 'x'?)"`` for the closest known name, or ``""``."""
    close = difflib.get_close_matches(str(name), [str(k) for k in known], n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


class Registry(Generic[T]):
    """A name → type mapping for one kind of thing (neuron types, synapse types, ...).

    Parameters
    ----------
    kind : str
        What the entries are, for messages (e.g. ``"neuron type"``).
    """

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._items: dict[str, T] = {}

    def register(self, name: str) -> Callable[[T], T]:
        """Class decorator registering ``cls`` under ``name``; a name can be taken only once."""

        def deco(cls: T) -> T:
            if name in self._items and self._items[name] is not cls:
                raise ValueError(f"{self.kind} '{name}' is already registered")
            self._items[name] = cls
            cls.type_name = name  # type: ignore[attr-defined]
            return cls

        return deco

    def get(self, name: str, where: Location | None = None, key: str | None = None) -> T:
        """Look a type up by name; an unknown name is a ConfigError listing the known ones."""
        try:
            return self._items[name]
        except (KeyError, TypeError):
            known = ", ".join(sorted(self._items))
            raise ConfigError(
                f"unknown {self.kind} '{name}'{did_you_mean(name, self._items)}; known: {known}",
                where,
                key,
            ) from None

    def __contains__(self, name: object) -> bool:
        return name in self._items

    def names(self) -> list[str]:
        """All registered names, sorted."""
        return sorted(self._items)


NEURONS: Registry = Registry("neuron type")
SYNAPSES: Registry = Registry("synapse type")
PATTERNS: Registry = Registry("pattern")
ARBORIZATIONS: Registry = Registry("arborization")
FUNCTIONS: Registry = Registry("function")
MODULES: Registry = Registry("module type")
