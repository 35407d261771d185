"""``paper``: the paper's iterated linearized least squares with the Moore-Penrose inverse.

Zhang, Guo & Li (2022), section V: the linear model ``d = J x`` (eq. 35, 36) with ``d`` the
measured-minus-model position error and ``J`` the identification Jacobian is solved by the
least-squares solution of minimum norm ``x = J^+ d`` (eq. 37, 38 with ``z = 0``); the
kinematic parameters are corrected and the step repeated (the paper's Fig. 7 iterations).
Faithfully, per iteration ``k``:

    ``x_{k+1} = x_k + pinv(J) (-r(x_k))``

with ``numpy.linalg.pinv`` at its default cut-off (no truncation beyond it), on the
**unscaled** Jacobian (internal units: lengths and radians mixed, as in the paper), no line
search, no damping. ``J`` is the paper's error model: the identification Jacobian at the
**nominal** parameters (the starting point; eq. 10-17 are evaluated with the nominal DH
values), computed once; the residual ``r`` is re-evaluated with the corrected parameters at
every iteration. All steps then lie in the row space of ``J``, so on the ``full`` formulation the
redundant directions get the pseudo-inverse's minimum-norm choice: ``d2`` and ``d3`` each take
half of ``d2 + d3`` (paper Table 4: 0.3152 / 0.3152), ``theta5`` / ``a5`` and ``d5`` / ``alpha5``
share their combinations likewise.

``extra={'jacobian': 'current'}`` re-linearizes at every iterate instead (Gauss-Newton with a
pinv step). On noise-free data this behaves differently on ``full``: the redundancy relations
of eq. 42 hold only to first order, the "redundant" singular values of ``J(x_k)`` away from the
nominal are small but above numpy's cut-off, and the iteration converges to the true errors of
all parameters (measured on the paper robot); with noise the same small singular values amplify
it (the paper's Fig. 9 behaviour).

Stops: ``CONVERGED`` when ``||dx|| <= tol (||x|| + tol)`` or when the step is at the round-off
level of the residual, ``||dx|| <= 10 ||J^+||_F eps ||W y||``
(:meth:`~optcal.problem.CalibrationProblem.roundoff_residual_norm`: with the fixed nominal
Jacobian the iteration converges linearly to steps of that size, which the relative test
alone never accepts when the errors are small and the measurement frame far); ``DIVERGED`` on non-finite values
or when the cost grew (beyond round-off: ``> best (1 + 1e-4) + 1e-14 cost_0``) in 5 consecutive
iterations (the best iterate is returned);
``MAX_ITERATIONS`` otherwise. Weights, covariances and IRLS weights enter through the
problem's whitened residual; with a robust loss the nominal Jacobian is re-weighted with the
current IRLS weights (and its pseudo-inverse recomputed) at every iteration.
"""
from __future__ import annotations

import numpy as np

from .base import Solver
from .result import Solution
from .space import all_finite, iteration_cost, small_step
from .status import Status, parse_extra

GROWTH_LIMIT = 5
ROUNDOFF_MARGIN = 10.0  # steps this many times the residual's round-off through J^+ are round-off


def _reweighted(J, rw, problem):
    """``J`` ``(n_rows, n_x)`` with pose ``i``'s data rows times ``sqrt(rw_i)``."""
    scale = np.ones(J.shape[0])
    scale[:problem.n_data] = np.repeat(np.sqrt(rw), problem.rows_per_pose)
    return J * scale[:, None]


class PaperSolver(Solver):
    """Iterated ``x += pinv(J) d`` (paper eq. 36-38; see the module docstring)."""

    name = "paper"
    supports = frozenset({"full", "reduced"})
    OPTIONS = {"jacobian": ("nominal", ("nominal", "current"))}

    def _solve(self, problem, options, recorder):
        mode = parse_extra(self.name, options.extra, self.OPTIONS)["jacobian"]
        x = self.start(problem, options)
        robust = problem.formulation.is_robust
        rw = problem.robust_weights(x) if robust else None
        r, J = problem.residual_and_jacobian(x, rw)
        J_plus = np.linalg.pinv(J) if all_finite(J) else None
        J_unit = problem.residual_and_jacobian(x)[1] if robust else None  # nominal J, unit IRLS weights
        cost0 = best_cost = iteration_cost(problem, x, r)
        growth = 0
        for it in range(1, int(options.max_iter) + 1):
            if not all_finite(r, J):
                return Solution(x, Status.DIVERGED, "non-finite residual or Jacobian", it - 1)
            if mode == "current":
                J_plus = np.linalg.pinv(J)
            elif robust and it > 1:  # the nominal J with the current IRLS row weights
                J_plus = np.linalg.pinv(_reweighted(J_unit, rw, problem))
            dx = J_plus @ (-r)  # paper eq. 38, z = 0
            roundoff = ROUNDOFF_MARGIN * float(np.linalg.norm(J_plus)) * problem.roundoff_residual_norm()
            x = x + dx
            if robust:
                rw = problem.robust_weights(x) if all_finite(x) else rw
            if mode == "current":
                r, J = problem.residual_and_jacobian(x, rw)
            else:
                r = problem.residual(x, rw)
            cost = iteration_cost(problem, x, r) if all_finite(r) else np.inf
            recorder.record(x, cost, float(np.linalg.norm(dx)))
            if not np.isfinite(cost):
                return Solution(x, Status.DIVERGED, "non-finite cost", it)
            # growth beyond round-off: relative 1e-4 plus a floor of 1e-14 of the initial cost
            growth = growth + 1 if cost > best_cost * (1 + 1e-4) + 1e-14 * cost0 else 0
            best_cost = min(best_cost, cost)
            if growth >= GROWTH_LIMIT:
                return Solution(recorder.best_x, Status.DIVERGED, f"cost grew in {GROWTH_LIMIT} "
                                f"consecutive iterations; best iterate returned", it)
            if small_step(dx, x, options.tol):
                return Solution(x, Status.CONVERGED, "relative step below tolerance", it)
            if float(np.linalg.norm(dx)) <= roundoff:
                return Solution(x, Status.CONVERGED, "step at the round-off level of the residual", it)
        return Solution(x, Status.MAX_ITERATIONS, f"{options.max_iter} iterations reached", int(options.max_iter))
