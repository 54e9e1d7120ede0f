"""neurosim: an IQR-style, rate-coded neural simulator.

A system (groups, connections, processes with modules, a per-tick schedule, recording) is
written in YAML, built once into arrays and stepped tick by tick::

    import neurosim
    spec = neurosim.load("systems/examples/wta_ring.yaml")
    sim = neurosim.Simulator(neurosim.build(spec))
    sim.run(100)
"""

import logging

__version__ = "0.1.0"

from . import types  # noqa: E402,F401  (registers the built-in types)
from .build import build  # noqa: E402
from .errors import BuildError, ConfigError, NeurosimError, SimulationError  # noqa: E402
from .simulator import Simulator  # noqa: E402
from .spec import dump, load, loads  # noqa: E402

logging.getLogger(__name__).addHandler(logging.NullHandler())

__all__ = ["BuildError", "ConfigError", "NeurosimError", "SimulationError", "Simulator",
           "build", "dump", "load", "loads", "__version__"]
