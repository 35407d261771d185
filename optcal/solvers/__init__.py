"""Solver back ends behind one interface (:mod:`.base`), selected by name (:mod:`.registry`).

>>> from optcal.solvers import get_solver
>>> result = get_solver("gauss-newton").solve(problem, {"max_iter": 50})
"""
from .base import Solver
from .history import HistoryRecorder, IterationRecord
from .result import Result, Solution, make_result
from .status import SolveOptions, Status
from .registry import available_solvers, get_solver, register, solver_class, solver_names

__all__ = ["HistoryRecorder", "IterationRecord", "Result", "Solution", "SolveOptions", "Solver", "Status",
           "available_solvers", "get_solver", "make_result", "register", "solver_class", "solver_names"]
