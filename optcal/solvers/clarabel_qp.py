"""``'clarabel'``: sequential convex programming with Clarabel's own Python API (no modelling layer).

Each step QP (:class:`~optcal.solvers.convex_step.StepQP`) is given to
``clarabel.DefaultSolver`` in its native form
``minimize 1/2 u^T P u + q^T u  s.t.  A u + s = b, s in K``:

* ``P`` = upper triangle of ``H`` (CSC), ``q`` = ``g``;
* zero cone (``ZeroConeT(k)``): ``E u + s = e`` (equalities);
* nonnegative cone (``NonnegativeConeT``): ``u + s = hi`` and ``-u + s = -lo`` on the bounded
  entries (with the box trust region: every entry, bounds merged with ``+-radius``);
* second-order cone (``SecondOrderConeT(n + 1)``, Euclidean trust region):
  ``s = (radius, u)``, i.e. rows ``[0; -I] u + s = [radius; 0]``.

Tolerances are those of :data:`~optcal.solvers.convex_step.CLARABEL_SETTINGS` (the ``cvxpy``
back end uses the same, so both give the same step). Native statuses are
``clarabel.SolverStatus`` names.
"""
from __future__ import annotations

import numpy as np

from .convex_step import CLARABEL_SETTINGS, ConvexStepSolver
from .status import Status


def clarabel_data(qp):
    """Clarabel's ``(P, q, A, b, cones)`` for ``qp`` (see the module docstring).

    Returns
    -------
    P : scipy.sparse.csc_matrix, shape ``(n, n)``, upper triangular
    q : ndarray, shape ``(n,)``
    A : scipy.sparse.csc_matrix, shape ``(m, n)``
    b : ndarray, shape ``(m,)``
    cones : list of clarabel cones
    """
    import clarabel
    import scipy.sparse as sp

    n = qp.n
    blocks, rhs, cones = [], [], []
    k = qp.E.shape[0]
    if k:
        blocks.append(sp.csc_matrix(qp.E))
        rhs.append(qp.e)
        cones.append(clarabel.ZeroConeT(k))
    index = np.arange(n) if qp.norm == "box" else np.flatnonzero(qp.bounded)
    if len(index):
        lo, hi = qp.box()
        I = sp.identity(n, format="csc")[index]
        blocks += [I, -I]
        rhs += [hi[index], -lo[index]]
        cones.append(clarabel.NonnegativeConeT(2 * len(index)))
    if qp.norm == "2":
        blocks.append(sp.vstack([sp.csc_matrix((1, n)), -sp.identity(n, format="csc")]))
        rhs.append(np.concatenate([[qp.radius], np.zeros(n)]))
        cones.append(clarabel.SecondOrderConeT(n + 1))
    A = sp.vstack(blocks, format="csc")
    P = sp.triu(sp.csc_matrix(qp.H), format="csc")
    return P, np.asarray(qp.g, dtype=float), A, np.concatenate(rhs), cones


def solve_step(qp):
    """Solve ``qp`` with Clarabel: ``(v (n,) or None, status name, iterations)``."""
    import clarabel

    P, q, A, b, cones = clarabel_data(qp)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    for key, value in CLARABEL_SETTINGS.items():
        setattr(settings, key, value)
    sol = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
    status = str(sol.status).split(".")[-1]
    u = np.array(sol.x, dtype=float) if len(sol.x) == qp.n else None
    return u, status, int(sol.iterations)


class ClarabelSolver(ConvexStepSolver):
    """Trust-region SCP whose steps are solved by Clarabel directly (see the module docstring and
    :class:`~optcal.solvers.convex_step.ConvexStepSolver` for the options)."""

    name = "clarabel"
    requires = ("clarabel", "scipy")
    STATUS_MAP = {
        "Solved": Status.CONVERGED,
        "AlmostSolved": Status.CONVERGED,
        "PrimalInfeasible": Status.INFEASIBLE,
        "AlmostPrimalInfeasible": Status.INFEASIBLE,
        "DualInfeasible": Status.SOLVER_FAILURE,
        "AlmostDualInfeasible": Status.SOLVER_FAILURE,
        "MaxIterations": Status.MAX_ITERATIONS,
        "MaxTime": Status.TIME_LIMIT,
        "NumericalError": Status.SOLVER_FAILURE,
        "InsufficientProgress": Status.SOLVER_FAILURE,
        "CallbackTerminated": Status.SOLVER_FAILURE,
        "Unsolved": Status.SOLVER_FAILURE,
    }

    def make_step_solver(self, settings):
        return solve_step
