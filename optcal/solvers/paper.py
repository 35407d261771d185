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

Many problems at once (``batch``: full, reduced; :meth:`Solver.solve_batch`): the same iteration,
:meth:`PaperSolver._iterate`, on a stack of ``K`` problems (:mod:`optcal.solvers.batch`); a single
solve is the stack of one. A stack's ``J^+`` comes from :func:`stacked_pinv`, one factorization
for all when the problems share their poses.
"""
from __future__ import annotations

import numpy as np

from ..linalg import lapack

from .base import Solver
from .batch import BatchRun, ManyProblems, OneProblem, OneRun, running
from .status import Status, parse_extra

GROWTH_LIMIT = 5
GREW_REASON = f"cost grew in {GROWTH_LIMIT} consecutive iterations; best iterate returned"
ROUNDOFF_MARGIN = 10.0  # steps this many times the residual's round-off through J^+ are round-off
CLEAR_RCOND = 1e-10
"""``dtrcon`` reciprocal condition of ``R`` above which no singular value of ``J = Q R`` can be near
pinv's cut-off ``1e-15 s_1`` (``s_n / s_1 >= rcond_1 / n``, and the estimate is within a small
factor of the true 1-norm value)."""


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
    batch = frozenset({"full", "reduced"})

    def _solve(self, problem, options, recorder):
        mode = parse_extra(self.name, options.extra, self.OPTIONS)["jacobian"]
        x0 = self.start(problem, options)
        run = OneRun(recorder, x0)
        self._iterate(OneProblem(problem, x0), lambda *start: run, options, mode)
        return run.solution()

    def _solve_batch(self, stacked, options, history):
        """:meth:`_solve` (``jacobian: nominal``) on the ``K`` problems of ``stacked`` (``J^+``
        from :func:`stacked_pinv`, one factorization for all when they share their poses)."""
        sp = ManyProblems(stacked)
        run, r_at_x = self._iterate(sp, lambda X, cost: BatchRun(sp.K, sp.n_x, X, cost, history), options,
                                    "nominal")
        return run.fit(r_at_x)

    def _iterate(self, sp, new_run, options, mode):
        """The iteration on the stack ``sp`` (:mod:`optcal.solvers.batch`); ``new_run(x0, cost0)``
        makes the run state. Returns the run, the data residuals at the final
        iterates ``(K, m)`` (NaN where not known; None for one problem, whose run keeps its own)."""
        max_iter, tol = int(options.max_iter), options.tol
        K = sp.K
        idx = np.arange(K)
        x = sp.x0()
        robust = sp.robust
        rw = sp.weights(idx, x) if robust else None
        r, J = sp.start(rw)
        if sp.shared_poses:  # one Jacobian for all
            finite = sp.finite(r) & np.repeat(sp.finite(J[:1]), K)
        else:
            finite = sp.finite(r, J)
        J_unit = sp.start()[1] if robust else None  # nominal J, unit IRLS weights
        cost = sp.costs(idx, x, r)
        run = new_run(x, 0.5 * sp.dots(r, r))
        r_at_x = np.full_like(r, np.nan) if sp.many else None  # one problem: its run keeps what it needs
        keep = run.stop(idx, sp.no(finite), Status.DIVERGED, "non-finite residual or Jacobian", 0)
        idx, x, r, cost, rw = running(keep, idx, x, r, cost, rw)
        pinv = stacked_pinv if sp.many else np.linalg.pinv
        J_plus = roundoff = None
        if len(idx):  # paper eq. 37: the pseudo-inverse of the nominal Jacobian
            if sp.shared_poses:  # one factorization, K right-hand sides
                J_plus = np.broadcast_to(pinv(J[:1]), (len(idx), sp.n_x, J.shape[1]))
            else:
                J = J if sp.every(keep) else J[keep]
                J_plus = pinv(J)
            roundoff = self._roundoff(sp, J_plus, idx)
        cost0 = best = cost  # rebound below, never changed in place
        growth = sp.each(0, len(idx))
        for it in range(1, max_iter + 1):
            if not len(idx):
                break
            if mode == "current":
                if it > 1:
                    keep = run.stop(idx, sp.no(sp.finite(J)), Status.DIVERGED, "non-finite residual or Jacobian", it - 1)
                    idx, x, r, J, cost0, best, growth = running(keep, idx, x, r, J, cost0, best, growth)
                    if not len(idx):
                        break
                J_plus = pinv(J)
                roundoff = self._roundoff(sp, J_plus, idx)
            elif robust and it > 1:  # the nominal J with the current IRLS row weights
                J_plus = pinv(_reweighted(J_unit, rw, sp.problem))  # (one problem)
                roundoff = self._roundoff(sp, J_plus, idx)
            dx = _step(J_plus, r) if sp.many else J_plus @ (-r)  # paper eq. 38, z = 0
            x = x + dx
            if robust:
                rw = sp.weights(idx, x) if sp.every(sp.finite(x)) else rw
            if mode == "current":
                r, J = sp.residual(idx, x, rw, jacobian=True)
            else:
                r = sp.residual(idx, x, rw)
            cost = sp.costs(idx, x, r)
            step = sp.norms(dx)
            run.record(idx, x, cost, step)
            if r_at_x is not None:
                r_at_x[idx] = r
            keep = sp.finite_values(cost)
            if not sp.every(keep):
                run.nonfinite[running(sp.no(keep), idx)[0]] = True
                keep = run.stop(idx, sp.no(keep), Status.DIVERGED, "non-finite cost", it, x)
            # growth beyond round-off: relative 1e-4 plus a floor of 1e-14 of the initial cost
            growth = (growth + 1) * (cost > best * (1 + 1e-4) + 1e-14 * cost0)
            best = sp.lesser(best, cost)
            grew = keep & (growth >= GROWTH_LIMIT)
            if sp.some(grew):
                keep &= run.stop(idx, grew, Status.DIVERGED, GREW_REASON, it, run.best(idx))
                if r_at_x is not None:
                    r_at_x[idx[grew]] = np.nan  # (many problems only)
            keep &= run.stop(idx, keep & (step <= tol * (sp.norms(x) + tol)), Status.CONVERGED,  # small_step
                             "relative step below tolerance", it, x)
            keep &= run.stop(idx, keep & (step <= roundoff), Status.CONVERGED,
                             "step at the round-off level of the residual", it, x)
            idx, x, r, J_plus, roundoff, cost0, best, growth, J, rw = running(
                keep, idx, x, r, J_plus, roundoff, cost0, best, growth, J if mode == "current" else None, rw)
        if len(idx):
            run.stop(idx, sp.each(True, len(idx)), Status.MAX_ITERATIONS, f"{options.max_iter} iterations reached",
                     max_iter, x)
        return run, r_at_x

    @staticmethod
    def _roundoff(sp, J_plus, idx):
        """Steps below this size ``(k,)`` are round-off: ``ROUNDOFF_MARGIN ||J^+||_F`` times the
        residual's round-off size."""
        if sp.shared_poses:
            return ROUNDOFF_MARGIN * sp.norms(J_plus[:1].reshape(1, -1)) * sp.roundoffs(idx)
        fro = sp.norms(J_plus.reshape(*J_plus.shape[:-2], -1))  # each problem's J^+ as one vector
        return ROUNDOFF_MARGIN * fro * sp.roundoffs(idx)


def _step(J_plus, r):
    """``J^+ (-r)`` of each problem ``(k, n)``."""
    return -np.matmul(J_plus, r[:, :, None])[:, :, 0]


def stacked_pinv(J):
    """``numpy.linalg.pinv`` of each ``J`` ``(K, m, n)``, ``m >= n`` (default cut-off ``1e-15 s_1``),
    from ``J = Q R``: ``R^{-1} Q^T`` where ``R`` is clearly nonsingular (LAPACK ``dtrcon``
    estimate above :data:`CLEAR_RCOND`: every singular value is far above the cut-off, so pinv
    keeps them all), else ``pinv(R) Q^T`` (same singular values and cut-off). Per trial, no
    ``m x n`` singular vectors: a third of the time of the SVD of ``J``."""
    K, m, n = J.shape
    if m < n or not K:
        return np.linalg.pinv(J)
    Q, R = np.linalg.qr(J)
    rc = np.array([lapack.dtrcon(R[k], norm="1", uplo="U", diag="N")[0] for k in range(K)])
    clear = rc > CLEAR_RCOND
    if clear.all():
        R_plus = np.linalg.inv(R)
    elif not clear.any():
        R_plus = np.linalg.pinv(R)
    else:
        R_plus = np.empty_like(R)
        R_plus[clear], R_plus[~clear] = np.linalg.inv(R[clear]), np.linalg.pinv(R[~clear])
    return np.matmul(R_plus, Q.transpose(0, 2, 1))
