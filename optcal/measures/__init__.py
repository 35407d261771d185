"""Campaigns: blocks of several measurement types in one fit.

* the types themselves (interface, registry, one module per type) are
  :mod:`optcal.measurement_types`, below the problem; ``measure_type`` and ``TYPES`` are
  re-exported here;
* :mod:`.campaign` reads a campaign file (``blocks:``) into blocks and nuisance entities;
* :mod:`.evaluate` evaluates a block's residual and AD Jacobian over its rows in fixed-size
  blocks (generated C when a compiler works);
* :mod:`.problem` the campaign problem (robot errors, frames and nuisance in one vector);
* :mod:`.gauges` names what a campaign cannot see; :mod:`.fit` solves and reports.
"""
from ..lazy import stub_exports

# the names: __init__.pyi (read by editors and type checkers, and by stub_exports)
__getattr__, __dir__, __all__ = stub_exports(__name__, globals())
