"""The registry of plot kinds and the options each kind declares.

A plot kind is a function ``f(trace, args) -> Figure``; ``args`` is an
:class:`argparse.Namespace` holding every plot option. A kind declares the options it reads
with :func:`plot_kind`; ``neurosim plot`` adds the options of every registered kind to its
parser (the engine knows only its own kinds' options, plugins bring theirs). Several kinds may
declare the same option (``--groups`` is one of both ``time`` and ``space``); they must agree
on everything but the help text.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from ..errors import ConfigError
from ..trace import Trace
from ..types.registry import Registry

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["PLOTS", "PlotFunction", "PlotOption", "kind_options", "kinds_using", "new_figure",
           "plot_kind", "plot_option", "plot_options"]

#: What a plot kind is: the trace and the parsed options in, a figure out.
PlotFunction = Callable[[Trace, argparse.Namespace], "Figure"]

#: Plot kinds by name: ``f(trace, args) -> Figure``.
PLOTS: Registry[PlotFunction] = Registry("plot kind")

INSTALL_HINT = "plotting needs matplotlib: pip install 'neurosim[plot]'"


@dataclass(frozen=True)
class PlotOption:
    """One command-line option of a plot kind, as given to ``ArgumentParser.add_argument``.

    Parameters
    ----------
    flag : str
        The option, e.g. ``"--sigma"``; its destination is the flag without dashes
        (``args.sigma``).
    help : str
        One line for ``neurosim plot --help``.
    settings : dict
        The other ``add_argument`` keywords (``type``, ``default``, ``metavar``, ``nargs``,
        ``choices``, ...).
    """

    flag: str
    help: str
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def dest(self) -> str:
        """The attribute of ``args`` that holds the option's value."""
        return self.flag.lstrip("-").replace("-", "_")

    @property
    def default(self) -> Any:
        """The value when the option is not given."""
        return self.settings.get("default")


def plot_option(flag: str, help: str, **settings: Any) -> PlotOption:
    """Declare a plot option: ``plot_option("--bins", "bins along ...", type=int, default=100)``."""
    return PlotOption(flag, help, settings)


_OPTIONS: dict[str, tuple[PlotOption, ...]] = {}


def plot_kind(name: str, *options: PlotOption) -> Callable[[PlotFunction], PlotFunction]:
    """Register a plot kind under ``name`` with the options it reads.

    Parameters
    ----------
    name : str
        The kind, as given to ``--kind``.
    *options : PlotOption
        The options the function reads from ``args`` (beyond ``--output``, ``--dpi`` and
        ``--title``, which every kind has).

    Returns
    -------
    callable
        The decorator; it returns the function unchanged.

    Raises
    ------
    ValueError
        If an option conflicts with the same option of another registered kind.
    """

    def deco(fn: PlotFunction) -> PlotFunction:
        known = {o.flag: o for o in plot_options().values()}
        for o in options:
            other = known.get(o.flag)
            if other is not None and other.settings != o.settings:
                raise ValueError(f"plot kind '{name}' declares {o.flag} with {o.settings}, "
                                 f"but another kind has {other.settings}")
        PLOTS.register(name)(fn)
        _OPTIONS[name] = tuple(options)
        return fn

    return deco


def kind_options(kind: str) -> tuple[PlotOption, ...]:
    """Return the options a registered kind declared (none for a bare ``PLOTS`` entry)."""
    return _OPTIONS.get(kind, ())


def plot_options() -> dict[str, PlotOption]:
    """Return every option of the registered kinds, once, by destination, in registration order."""
    out: dict[str, PlotOption] = {}
    for opts in _OPTIONS.values():
        for o in opts:
            out.setdefault(o.dest, o)
    return out


def kinds_using(dest: str) -> list[str]:
    """Return the registered kinds that declare the option ``dest``, in registration order."""
    return [kind for kind, opts in _OPTIONS.items() if any(o.dest == dest for o in opts)]


def matplotlib_module() -> Any:
    """Import matplotlib, or raise the ConfigError that says how to install it."""
    try:
        import matplotlib
    except ImportError as e:
        raise ConfigError(INSTALL_HINT) from e
    return matplotlib


def new_figure(figsize: tuple[float, float]) -> Figure:
    """Make a figure without pyplot (no display, no backend state; freed when unreferenced).

    Parameters
    ----------
    figsize : (float, float)
        Width and height in inches.

    Returns
    -------
    matplotlib.figure.Figure
        A figure with the constrained layout engine.
    """
    matplotlib_module()
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, layout="constrained")
