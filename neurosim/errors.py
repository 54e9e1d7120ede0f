"""Exception hierarchy: one root, specific subclasses, each naming where the problem came from."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Location:
    """A place in a source file (1-based line and column), or on the command line."""

    file: str
    line: int = 0
    col: int = 0

    def __str__(self) -> str:
        if self.line <= 0:
            return self.file
        return f"{self.file}:{self.line}:{self.col}"


class NeurosimError(Exception):
    """Root of every error neurosim raises on purpose."""


class ConfigError(NeurosimError):
    """A problem in a system file, an override or another user input (CLI exit code 2).

    Parameters
    ----------
    message : str
        What is wrong and what was expected.
    location : Location, optional
        Where it is; printed as ``FILE:LINE:COL``.
    key : str, optional
        The dotted key path, e.g. ``processes.body.groups.prox.neuron.threshold``.
    """

    def __init__(self, message: str, location: Location | None = None, key: str | None = None):
        self.message = message
        self.location = location
        self.key = key
        super().__init__(str(self))

    def __str__(self) -> str:
        where = f"{self.location}: " if self.location else ""
        what = f"{self.key}: " if self.key else ""
        return f"{where}error: {what}{self.message}"


class ConfigErrors(ConfigError):
    """Several configuration problems, reported together."""

    def __init__(self, errors: list[ConfigError]):
        self.errors = errors
        first = errors[0]
        super().__init__(first.message, first.location, first.key)

    def __str__(self) -> str:
        return "\n".join(ConfigError.__str__(e) for e in self.errors)


class BuildError(ConfigError):
    """The spec is well-formed but cannot be built (e.g. a port shape mismatch); exit code 2."""


class SimulationError(NeurosimError):
    """A failure while the simulation runs (e.g. a NaN in a state); CLI exit code 1."""
