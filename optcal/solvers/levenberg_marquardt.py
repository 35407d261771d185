"""``levenberg-marquardt``: Levenberg-Marquardt with Nielsen's damping update.

In the scaled coordinates ``z`` of :class:`~optcal.solvers.space.ScaledSpace` (so the damping
``mu ||dz||^2`` treats a length error and an angle error times ``L`` alike, and constraints are
eliminated), each iteration solves the damped problem

    ``min ||r + J dz||^2 + mu ||dz||^2``   as the least-squares system ``[J; sqrt(mu) I] dz = [-r; 0]``

(no normal equations), and accepts the step when the gain ratio
``rho = (cost - cost_new) / (predicted decrease)`` is positive. Nielsen's rule:
``mu *= max(1/3, 1 - (2 rho - 1)^3)``, ``nu = 2`` on success; ``mu *= nu``, ``nu *= 2`` on
failure. Start ``mu = 1e-6 max diag(J^T J)`` (option ``extra={"mu0": ...}``, the relative factor).
On rank-deficient problems (``full``) the step is the truncated one of
:func:`optcal.solvers.min_norm.minimum_norm_step` (at most the analysis' rank, at its ``rtol``,
option ``extra={"rcond": ...}``): redundant directions are not moved at all, so LM ends at the
same minimum-norm point as ``gauss-newton``. The stopping tests include Gauss-Newton's
round-off floor (no decrease possible while the step is below ``sqrt(tol)`` relative), so both
report the same status at the same point. Robust losses: IRLS weights refreshed after each accepted step.

Stops: ``CONVERGED`` when an accepted step satisfies ``||dz|| <= tol (||z|| + tol)`` or the
gradient ``||J^T r||_inf <= tol * max(1, cost)``; ``DIVERGED`` on non-finite values or when
``mu`` exceeds ``1e30`` without an acceptable step; ``MAX_ITERATIONS`` otherwise (one iteration
= one linear solve).
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from ..linalg import lapack

from .base import Solver
from .min_norm import minimum_norm_step, rank_cap, step_rcond, triangular_factor
from .result import Solution
from .space import ScaledSpace, all_finite, iteration_cost, small_step
from .status import Status, parse_extra

MU_MAX = 1e30
MU0 = 1e-6  # relative initial damping; measured: 1e-3 and 1e-9 need more iterations


def damped_step(J, r, mu: float):
    """``argmin ||r + J dz||^2 + mu ||dz||^2`` via QR of the stacked system, ``(n,)`` (one LAPACK
    ``dgels``: Householder QR and the triangular solve, no Python-level factors)."""
    m, n = J.shape
    A = np.zeros((m + n, n), order="F")
    A[:m] = J
    A[m:].flat[:: n + 1] = np.sqrt(mu)
    b = np.zeros(m + n)
    b[:m] = -r
    _, x, info = lapack.dgels(A, b, overwrite_a=1, overwrite_b=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"dgels failed (info {info})")
    return x[:n]


@lru_cache(maxsize=16)
def _strictly_lower(n: int) -> np.ndarray:
    return np.flatnonzero(np.tri(n, n, -1, dtype=bool))


def _upper(R) -> bool:
    """True when the square ``R`` is upper triangular (exact zeros below the diagonal)."""
    return not np.take(R, _strictly_lower(R.shape[0])).any()


def compressed_factor(J, r):
    """``(R, Q^T r)`` of ``J`` ``(m, n)``, ``r`` ``(m,)``: ``J`` itself when it is the compressed
    pair of :mod:`optcal.problem.reduction` (``[R; 0]``, ``R`` upper triangular: its QR is
    ``R``), else :func:`~optcal.solvers.min_norm.triangular_factor`."""
    n = J.shape[1]
    if J.shape[0] == n + 1 and not J[n].any() and _upper(J[:n]):
        return J[:n], r[:n]
    return triangular_factor(J, r)


def undamped_step(R, qtr, rcond: float, cap):
    """The minimum-norm undamped step ``-R^+ qtr`` (:func:`~optcal.solvers.min_norm.minimum_norm_step`
    at ``rcond``, ``cap``), by a triangular solve when ``R`` is square, upper triangular and so
    well conditioned that no singular value can be cut (LAPACK ``dtrcon``: the 1-norm condition
    bounds ``s_1 / s_n`` within a factor ``n``; kept 1000 times below ``1 / rcond``), ``(n,)`` or
    None."""
    n = R.shape[1]
    if cap is None and R.shape[0] == n and _upper(R):
        rc, info = lapack.dtrcon(R, norm="1", uplo="U")
        if info == 0 and rc * (1e-3 / n) > rcond:
            step, info = lapack.dtrtrs(R, qtr, lower=0)
            if info == 0:
                return -step
    return minimum_norm_step(R=R, qtr=qtr, rcond=rcond, rank=cap)[0]


class LevenbergMarquardtSolver(Solver):
    """Levenberg-Marquardt (see the module docstring)."""

    name = "levenberg-marquardt"
    supports = frozenset({"full", "reduced", "constrained", "regularized"})
    OPTIONS = {"mu0": (MU0, float), "rcond": (None, float)}  # rcond None: min_norm.step_rcond

    def _solve(self, problem, options, recorder):
        space = ScaledSpace(problem)
        z = space.z(self.start(problem, options))
        robust = problem.formulation.is_robust
        rw = problem.robust_weights(space.x(z)) if robust else None
        r, J = space.reduced_residual_and_jacobian(z, rw)
        if not all_finite(r, J):
            return Solution(space.x(z), Status.DIVERGED, "non-finite residual or Jacobian at the start", 0)
        settings = parse_extra(self.name, options.extra, self.OPTIONS)
        rcond = step_rcond(problem, settings["rcond"])
        cap = rank_cap(problem, J, rcond)
        truncated = cap is not None
        mu = settings["mu0"] * max(float((J * J).sum(axis=0).max()), 1e-300)  # methods: no dispatch layer
        nu = 2.0
        cost = 0.5 * float(r @ r)
        accepted = 0
        factor = gn = None  # QR of (J, r) and the undamped step at the current iterate, made once
        for it in range(1, int(options.max_iter) + 1):
            g = J.T @ r
            if float(np.abs(g).max()) <= options.tol * max(1.0, cost):
                return Solution(space.x(z), Status.CONVERGED, "gradient below tolerance", it - 1,
                                {"mu": mu, "accepted": accepted})
            if truncated and factor is None:
                factor = compressed_factor(J, r)
            dz = minimum_norm_step(R=factor[0], qtr=factor[1], rcond=rcond, rank=cap, mu=mu)[0] if truncated \
                else damped_step(J, r, mu)
            if dz is None:
                return Solution(space.x(z), Status.SOLVER_FAILURE, "singular step: zero Jacobian", it - 1)
            Jdz = J @ dz
            predicted = -(float(g @ dz) + 0.5 * float((Jdz * Jdz).sum()))
            r_new, J_new = space.reduced_residual_and_jacobian(z + dz, rw)
            c_new = 0.5 * float(r_new @ r_new) if all_finite(r_new) else np.inf
            rho = (cost - c_new) / predicted if predicted > 0 else -1.0
            if math.isfinite(c_new) and all_finite(J_new) and rho > 0:
                z = z + dz
                x = space.x(z)
                accepted += 1
                mu *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
                nu = 2.0
                if robust:
                    rw = problem.robust_weights(x)
                    r_new, J_new = space.reduced_residual_and_jacobian(z, rw)
                r, J, cost = r_new, J_new, 0.5 * float(r_new @ r_new)
                factor = gn = None
                recorder.record(x, iteration_cost(problem, x, r),
                                space.x_norm(dz))
                if small_step(dz, z, options.tol):
                    return Solution(x, Status.CONVERGED, "relative step below tolerance", it,
                                    {"mu": mu, "accepted": accepted})
            else:
                if predicted <= 0 and small_step(dz, z, np.sqrt(options.tol)):
                    return Solution(space.x(z), Status.CONVERGED, "no predicted decrease (round-off floor)",
                                    it, {"mu": mu, "accepted": accepted})
                if gn is None:  # rejected steps at one iterate share it
                    if factor is None:
                        factor = compressed_factor(J, r)
                    gn = undamped_step(*factor, rcond, cap)
                if gn is not None and small_step(gn, z, np.sqrt(options.tol)):  # as gauss-newton's floor
                    return Solution(space.x(z), Status.CONVERGED, "no decrease along the step at the "
                                    "round-off floor", it, {"mu": mu, "accepted": accepted})
                mu *= nu
                nu *= 2.0
                if mu > MU_MAX:
                    return Solution(space.x(z), Status.DIVERGED, "damping exceeded 1e30 without an "
                                    "acceptable step", it, {"mu": mu, "accepted": accepted})
        return Solution(space.x(z), Status.MAX_ITERATIONS, f"{options.max_iter} iterations reached",
                        int(options.max_iter), {"mu": mu, "accepted": accepted})
