"""Import IQR system files (``.iqr``) as neurosim YAML: ``neurosim import-iqr FILE.iqr``.

An IQR system file (``docs/iqr.md`` §1, DTD ``iqrSystem.dtd``) is read as tolerantly as
IQR itself reads it and written as a neurosim system (docs/design.md §4, README "Writing a system").
The result carries a header comment naming the source file and listing everything that could
not be carried over; the details are repeated as comments next to the affected items.

The package, by concept: :mod:`.tables` (IQR names → neurosim types and parameters, with the
whole mapping in its docstring), :mod:`.reader` (the XML with line numbers, IQR's attribute
texts), :mod:`.conversion` (notes and parameter values), :mod:`.groups` and
:mod:`.connections` (the two halves of a system) and :mod:`.importer` (the whole file, the
command). The YAML text is written by :mod:`neurosim.spec.commented`.
"""

from .importer import add_parser, cmd_import, convert

__all__ = ["add_parser", "cmd_import", "convert"]
