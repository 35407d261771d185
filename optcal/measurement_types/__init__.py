"""Measurement types: what one observation of a campaign block is, and its residual.

* :mod:`.base` the interface of a type (:class:`MeasureType`, :class:`Block`, :class:`Entity`);
* :mod:`.registry` the types by campaign ``type:`` name (:func:`measure_type`, :data:`TYPES`);
* one module per type: :mod:`.position`, :mod:`.pose`, :mod:`.pivot`, :mod:`.distance`,
  :mod:`.plane`, :mod:`.markers`.

The types sit below the problem (:mod:`optcal.problem` asks a type for its rows and residual),
the analysis and the solvers; campaigns of several types in one fit are :mod:`optcal.measures`.
Adding a type: its module here and one line in :data:`.registry.TYPES`.
"""
from ..lazy import stub_exports

# the names: __init__.pyi (read by editors and type checkers, and by stub_exports)
__getattr__, __dir__, __all__ = stub_exports(__name__, globals())
