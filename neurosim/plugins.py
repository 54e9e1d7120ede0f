"""Plugins: third-party types and modules.

They are registered through the entry-point group ``neurosim.plugins``. A system lists the
plugins it needs under ``plugins:``; an entry point's object is a callable that registers its
types (e.g. ``synthant = "synthant:register"``).
"""

from __future__ import annotations

from importlib.metadata import EntryPoint, entry_points

from .errors import ConfigError, Location
from .spec.schema import SystemSpec
from .types.registry import did_you_mean

GROUP = "neurosim.plugins"
_loaded: set[str] = set()


def available() -> dict[str, EntryPoint]:
    """Return the installed plugins, by name."""
    return {ep.name: ep for ep in entry_points(group=GROUP)}


def load_plugin(name: str, where: Location | None = None, key: str | None = None) -> None:
    """Import and register one plugin (once per process)."""
    if name in _loaded:
        return
    eps = available()
    if name not in eps:
        known = ", ".join(sorted(eps)) or "none installed"
        raise ConfigError(f"unknown plugin '{name}'{did_you_mean(name, eps)}; installed: {known}",
                          where, key)
    eps[name].load()()
    _loaded.add(name)


def load_plugins(spec: SystemSpec) -> None:
    """Load every plugin a system lists under ``plugins:``."""
    for i, name in enumerate(spec.plugins):
        load_plugin(name, spec.where(("plugins", i)), f"plugins.{i}")
