"""``'cvxpy'``: sequential convex programming, each step a cvxpy QP (:mod:`.convex_step`).

The step QP of :class:`~optcal.solvers.convex_step.StepQP` is modelled once per structure
(number of variables, of equalities, trust-region norm and which entries are bounded) with
cvxpy :class:`~cvxpy.Parameter` s and re-solved with new data at every step (DPP: cvxpy
canonicalizes once and only re-fills the numbers)::

    minimize    1/2 sum_squares(F u) + g^T u       F^T F = H   (Cholesky of H)
    subject to  E u == e                           (when there are equalities)
                lo <= u <= hi                      (box trust region merged with the bounds), or
                norm(u, 2) <= radius, lo_b <= u_b <= hi_b   (Euclidean trust region, bounded entries)

QP solver (extra option ``qp_solver``): ``'clarabel'`` (default, interior point, tolerances
1e-10), ``'osqp'`` (operator splitting, 1e-10, polished, warm started; no Euclidean trust
region: it takes no cones) or ``'scs'`` (conic splitting, 1e-9).
"""
from __future__ import annotations

import threading
import warnings
from functools import lru_cache

import numpy as np

from ..errors import SolverError
from .convex_step import CLARABEL_SETTINGS, ConvexStepSolver
from .status import Status

QP_SOLVERS = ("clarabel", "osqp", "scs")
_NATIVE = {"clarabel": "CLARABEL", "osqp": "OSQP", "scs": "SCS"}
_SOLVER_OPTIONS = {
    "clarabel": dict(CLARABEL_SETTINGS),
    "osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "polishing": True, "max_iter": 50000},
    "scs": {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 100000},
}


class _StepModel:
    """The parametrized cvxpy problem of one structure, with a lock (parameters are state)."""

    def __init__(self, structure: tuple):
        import cvxpy as cp

        n, k, norm, mask = structure
        self.u = u = cp.Variable(n, name="u")
        self.F = cp.Parameter((n, n), name="F")
        self.g = cp.Parameter(n, name="g")
        cons = []
        self.E = self.e = None
        if k:
            self.E, self.e = cp.Parameter((k, n), name="E"), cp.Parameter(k, name="e")
            cons.append(self.E @ u == self.e)
        self.radius = None
        if norm == "box":
            self.index = np.arange(n)
        else:
            self.radius = cp.Parameter(nonneg=True, name="radius")
            cons.append(cp.norm(u, 2) <= self.radius)
            self.index = np.flatnonzero(np.asarray(mask, dtype=bool))
        self.lo = self.hi = None
        if len(self.index):
            m = len(self.index)
            self.lo, self.hi = cp.Parameter(m, name="lo"), cp.Parameter(m, name="hi")
            cons += [self.lo <= u[self.index], u[self.index] <= self.hi]
        self.problem = cp.Problem(cp.Minimize(0.5 * cp.sum_squares(self.F @ u) + self.g @ u), cons)
        self.lock = threading.Lock()

    def solve(self, qp, qp_solver: str):
        """Set the parameters from ``qp`` and solve; ``(v or None, cvxpy status, iterations)``."""
        import cvxpy as cp

        with self.lock:
            self.F.value, self.g.value = qp.factor(), qp.g
            if self.E is not None:
                self.E.value, self.e.value = qp.E, qp.e
            if self.radius is not None:
                self.radius.value = qp.radius
            if self.lo is not None:
                lo, hi = qp.box()
                self.lo.value, self.hi.value = lo[self.index], hi[self.index]
            try:
                with warnings.catch_warnings():  # 'inaccurate' is reported through the status
                    warnings.simplefilter("ignore", UserWarning)
                    # warm start only for OSQP: with warm_start=True a re-solved Clarabel model
                    # returned 'optimal_inaccurate' on a QP it solves to 'optimal' from scratch
                    self.problem.solve(solver=_NATIVE[qp_solver], warm_start=qp_solver == "osqp",
                                       **_SOLVER_OPTIONS[qp_solver])
            except cp.error.SolverError:
                return None, "solver_error", 0
            status = self.problem.status
            u = None if self.u.value is None else np.array(self.u.value, dtype=float)
            stats = self.problem.solver_stats
            iters = int(stats.num_iters or 0) if stats is not None else 0
            return u, status, iters


@lru_cache(maxsize=64)
def step_model(structure: tuple) -> _StepModel:
    """The cvxpy model of :meth:`StepQP.structure` ``structure`` (built once, cached)."""
    return _StepModel(structure)


class CvxpySolver(ConvexStepSolver):
    """Trust-region SCP whose steps are cvxpy QPs (see the module docstring and
    :class:`~optcal.solvers.convex_step.ConvexStepSolver` for the common options).

    Extra options (``SolveOptions.extra``)
    --------------------------------------
    qp_solver : {'clarabel', 'osqp', 'scs'}
        Default 'clarabel'.
    """

    name = "cvxpy"
    requires = ("cvxpy",)
    QP_OPTIONS = {"qp_solver": ("clarabel", QP_SOLVERS)}
    STATUS_MAP = {
        "optimal": Status.CONVERGED,
        "optimal_inaccurate": Status.CONVERGED,
        "infeasible": Status.INFEASIBLE,
        "infeasible_inaccurate": Status.INFEASIBLE,
        "unbounded": Status.SOLVER_FAILURE,
        "unbounded_inaccurate": Status.SOLVER_FAILURE,
        "infeasible_or_unbounded": Status.INFEASIBLE,
        "user_limit": Status.MAX_ITERATIONS,
        "solver_error": Status.SOLVER_FAILURE,
    }

    def make_step_solver(self, settings):
        qp_solver = settings["qp_solver"]
        if qp_solver == "osqp" and settings["trust_region"] == "2":
            raise SolverError("solver 'cvxpy', option 'qp_solver': 'osqp' takes no second-order cone; "
                              "use trust_region 'box' or qp_solver 'clarabel' / 'scs'")

        def solve(qp):
            return step_model(qp.structure()).solve(qp, qp_solver)

        return solve
