"""Solver registry: select a back end by name.

Built-in names and where they live (imported lazily, on first use):

==================== ================================= ======================================
name                 module                            back end
==================== ================================= ======================================
paper                optcal.solvers.paper              iterated pinv least squares (eq. 36-38)
gauss-newton         optcal.solvers.gauss_newton       truncated-SVD Gauss-Newton + line search
levenberg-marquardt  optcal.solvers.levenberg_marquardt Levenberg-Marquardt (scaled damping)
scipy                optcal.solvers.scipy_ls           scipy.optimize.least_squares
ipopt                optcal.solvers.ipopt              CasADi nlpsol('ipopt')
sqp                  optcal.solvers.sqp                CasADi sqpmethod, Gauss-Newton Hessian
cvxpy                optcal.solvers.cvxpy_scp          SCP with cvxpy QPs
clarabel             optcal.solvers.clarabel_qp        SCP with Clarabel's own API
==================== ================================= ======================================

A lazily registered module must define a :class:`~optcal.solvers.base.Solver` subclass whose
``name`` equals the registered name. A module that does not exist (or fails to import because
a dependency is missing) gives ``SolverError("solver 'x' is not available: ...")``; an unknown
name gives a ``SolverError`` listing the available solvers.
"""
from __future__ import annotations

import importlib

from ..errors import SolverError
from .base import Solver
from .builtin import BUILTIN as _BUILTIN
from .status import unavailable


_registry: dict[str, object] = dict(_BUILTIN)  # name -> Solver subclass or module path


def register(solver_cls=None, *, name: str | None = None, module: str | None = None):
    """Register a Solver subclass (usable as a class decorator), or a lazy ``module`` for ``name``."""
    if module is not None:
        _registry[name] = module
        return None
    if solver_cls is None or not (isinstance(solver_cls, type) and issubclass(solver_cls, Solver)):
        raise TypeError("register() takes a Solver subclass or name=..., module=...")
    _registry[name or solver_cls.name] = solver_cls
    return solver_cls


def solver_names() -> list[str]:
    """Every registered name (available or not), registration order."""
    return list(_registry)


def _resolve(name: str) -> type:
    target = _registry[name]
    if isinstance(target, type):
        return target
    try:
        mod = importlib.import_module(target)
    except ModuleNotFoundError as exc:
        raise SolverError(unavailable(name, exc.name)) from None
    for obj in vars(mod).values():
        if isinstance(obj, type) and issubclass(obj, Solver) and obj is not Solver and obj.name == name:
            _registry[name] = obj
            return obj
    raise SolverError(f"solver '{name}' is not available: module '{target}' defines no solver named '{name}'")


def solver_class(name: str) -> type:
    """The Solver subclass registered as ``name``."""
    if name not in _registry:
        raise SolverError(f"unknown solver '{name}' (available: {', '.join(available_solvers())})")
    return _resolve(name)


def get_solver(name: str) -> Solver:
    """An instance of the solver ``name``.

    Raises
    ------
    SolverError
        Unknown name (the message lists the available ones), or a back end whose module or
        required packages are missing.
    """
    cls = solver_class(name)
    missing = cls.missing_modules()
    if missing:
        raise SolverError(unavailable(name, missing[0]))
    return cls()


def available_solvers() -> list[str]:
    """Registered names whose module imports and whose required packages are installed."""
    out = []
    for name in list(_registry):
        try:
            cls = _resolve(name)
        except SolverError:
            continue
        if cls.available():
            out.append(name)
    return out
