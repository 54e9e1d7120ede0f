"""YAML → validated spec objects, with ``FILE:LINE:COL`` on every error."""

from .load import dump, load, loads
from .schema import SystemSpec

__all__ = ["SystemSpec", "dump", "load", "loads"]
