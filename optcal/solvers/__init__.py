"""Solver back ends behind one interface (:mod:`.base`), selected by name (:mod:`.registry`).

>>> from optcal.solvers import get_solver
>>> result = get_solver("gauss-newton").solve(problem, {"max_iter": 50})

Names load on first use (:mod:`optcal.lazy`); :mod:`.builtin` lists the built-in back ends
without importing any.
"""
from ..lazy import lazy_exports

_EXPORTS = {
    "Solver": "optcal.solvers.base",
    **dict.fromkeys(("HistoryRecorder", "IterationRecord"), "optcal.solvers.history"),
    **dict.fromkeys(("Result", "Solution", "make_result"), "optcal.solvers.result"),
    **dict.fromkeys(("SolveOptions", "Status"), "optcal.solvers.status"),
    **dict.fromkeys(("available_solvers", "get_solver", "register", "solver_class", "solver_names"),
                    "optcal.solvers.registry"),
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
