"""The ``paper`` and ``gauss-newton`` solves of many trials at once (stacked numpy, one C call per step).

:func:`paper_fit` and :func:`gauss_newton_fit` run the iterations of
:class:`optcal.solvers.paper.PaperSolver` (nominal Jacobian) and
:class:`optcal.solvers.gauss_newton.GaussNewtonSolver` on the unweighted ``full`` / ``reduced``
problems of ``K`` trials (position or pose rows with unit weights, no frames, no bounds,
constraints, regularization or robust loss: :func:`optcal.study.batch.batched_entries` decides),
with the same steps, stopping tests, statuses and reasons; :func:`finish` applies what
:meth:`optcal.solvers.base.Solver.solve` adds (best iterate for a non-finite one, the
far-above-noise check). Each trial's evaluations go through the same C code as a single solve
(:mod:`optcal.study.stacked`), and every linear-algebra step is a per-trial slice of a stacked
call (``matmul`` / ``pinv`` over ``(K, ...)`` stacks, row-wise reductions, or a per-trial call):
a trial's numbers do not depend on which, or how many, other trials share its chunk. The
cross-check against the single-trial solvers is in ``tests/study/test_batch.py``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
import scipy.linalg.lapack

from ..kinematics.hoist import joint_features
from ..problem.noise import LENGTH_CEILING, NoiseModel, far_above_noise
from ..solvers.base import Status
from ..solvers.gauss_newton import (ARMIJO_C, FLOOR_REASON, MAX_HALVINGS, NORMAL_EQUATIONS_RCOND, STEP_REASON,
                                     truncated_svd_step)
from ..solvers.paper import GROWTH_LIMIT, ROUNDOFF_MARGIN

EPS = np.finfo(float).eps
CLEAR_RCOND = 1e-10
"""``dtrcon`` reciprocal condition of ``R`` above which no singular value of ``J = Q R`` can be near
pinv's cut-off ``1e-15 s_1`` (``s_n / s_1 >= rcond_1 / n``, and the estimate is within a small
factor of the true 1-norm value)."""


@dataclass
class StackedProblem:
    """The data rows of one formulation over ``K`` trials.

    Attributes
    ----------
    model : StackedKinematics
    columns : tuple of int
        Kinematic-vector columns of the variables (``n_x``).
    scales : ndarray, shape ``(n_x,)``
        Column scales (:meth:`ParameterLayout.column_scales`).
    Q : ndarray, shape ``(K, M, N)``; Y : ndarray, shape ``(K, M, ydim)``
    roundoff : ndarray, shape ``(K,)``
        :meth:`CalibrationProblem.roundoff_residual_norm` of each trial.
    """

    model: object
    columns: tuple
    scales: np.ndarray
    Q: np.ndarray
    Y: np.ndarray
    roundoff: np.ndarray

    @property
    def n_x(self) -> int:
        return len(self.columns)

    shared_poses: bool = False
    """Every trial has the same commanded poses (``vary: false`` or a pose file): the Jacobian at
    the start is that of trial 0 for all (and so is its pseudo-inverse)."""
    features: np.ndarray = None
    start: tuple = None
    """``(r, J)`` at ``x = 0`` of all ``K`` trials, computed on first use (shared by the entries of
    one formulation)."""

    def residual(self, idx, X, jacobian=False):
        if self.features is None:  # [q, cos q, sin q] of the poses, once
            K, M, N = self.Q.shape
            self.features = joint_features(self.Q.reshape(K * M, N)).reshape(K, M, 3 * N)
        return self.model.residual(self.columns, X, self.Q[idx], self.Y[idx], jacobian, self.features[idx])

    def at_start(self):
        """Residual ``(K, M * rows)`` and Jacobian ``(K, M * rows, n_x)`` at ``x = 0`` (the start)."""
        if self.start is None:
            K = len(self.Q)
            idx, x = np.arange(K), np.zeros((K, self.n_x))
            if self.shared_poses:
                _, J = self.residual(idx[:1], x[:1], jacobian=True)
                self.start = self.residual(idx, x), np.broadcast_to(J, (K, *J.shape[1:]))
            else:
                self.start = self.residual(idx, x, jacobian=True)
        return self.start


@dataclass
class Fit:
    """Per-trial outcome of one entry over ``K`` trials (the parts of a Result a study records)."""

    x: np.ndarray
    status: list
    reason: list
    iterations: np.ndarray
    r: np.ndarray                        # data residual at x (K, M * rows), NaN where not known
    history: dict = field(default_factory=dict)   # trial -> [(x, cost)] for the history trials
    best_x: np.ndarray = None
    best_cost: np.ndarray = None
    nonfinite: np.ndarray = None         # (K,) bool: the cost at x is not finite


class _Run:
    """State of a stacked solve: active trials, best iterates, histories, outcomes."""

    def __init__(self, K, n_x, x0, cost0, history):
        self.x = x0.copy()
        self.status = [None] * K
        self.reason = [None] * K
        self.iterations = np.zeros(K, dtype=int)
        self.r = None
        self.best_x = np.full((K, n_x), np.nan)
        self.best_cost = np.full(K, np.inf)
        self.nonfinite = np.zeros(K, dtype=bool)  # stopped on a non-finite cost
        self.history = {int(k): [] for k in history}
        self._traced = np.zeros(K, dtype=bool)
        self._traced[list(self.history)] = True
        self.record(np.arange(K), x0, cost0)

    def record(self, idx, X, cost):
        """:meth:`HistoryRecorder.record` for the trials ``idx`` (iterates ``X``, costs)."""
        ok = np.isfinite(X.sum(axis=1)) & np.isfinite(cost) & (cost < self.best_cost[idx])
        self.best_cost[idx[ok]] = cost[ok]
        self.best_x[idx[ok]] = X[ok]
        for j in np.flatnonzero(self._traced[idx]):
            self.history[int(idx[j])].append((X[j].copy(), float(cost[j])))

    def stop(self, idx, where, status, reason, it, X=None):
        """End the trials ``idx[where]`` at iteration(s) ``it`` with iterate ``X[where]`` (default the
        current one). Returns the mask of trials still running."""
        if not where.any():
            return ~where
        for j in np.flatnonzero(where):
            k = idx[j]
            self.status[k], self.reason[k] = status, reason
            self.iterations[k] = it
            if X is not None:
                self.x[k] = X[j]
        return ~where

    def fit(self, r_at_x) -> Fit:
        return Fit(self.x, self.status, self.reason, self.iterations, r_at_x, self.history, self.best_x,
                   self.best_cost, self.nonfinite)


def _running(keep, *arrays):
    """``arrays`` restricted to the trials still running (``keep``; the arrays themselves when all are)."""
    return arrays if keep.all() else tuple(a[keep] for a in arrays)


def _row_dot(a, b):
    """Dot products along the last axis (``(..., n) -> (...)``)."""
    return np.einsum("...j,...j->...", a, b)


def _norms(a):
    return np.sqrt(_row_dot(a, a))


def _finite_rows(a):
    return np.isfinite(a.reshape(len(a), -1).sum(axis=1))


def _small_step(step, x, tol):
    """:func:`optcal.solvers.space.small_step` of each step (last axis)."""
    return _norms(step) <= tol * (_norms(x) + tol)


def _pinv(J):
    """``numpy.linalg.pinv`` of each ``J`` ``(K, m, n)``, ``m >= n`` (default cut-off ``1e-15 s_1``),
    from ``J = Q R``: ``R^{-1} Q^T`` where ``R`` is clearly nonsingular (LAPACK ``dtrcon``
    estimate above :data:`CLEAR_RCOND`: every singular value is far above the cut-off, so pinv
    keeps them all), else ``pinv(R) Q^T`` (same singular values and cut-off). Per trial, no
    ``m x n`` singular vectors: a third of the time of the SVD of ``J``."""
    K, m, n = J.shape
    if m < n or not K:
        return np.linalg.pinv(J)
    Q, R = np.linalg.qr(J)
    rc = np.array([scipy.linalg.lapack.dtrcon(R[k], norm="1", uplo="U", diag="N")[0] for k in range(K)])
    clear = rc > CLEAR_RCOND
    if clear.all():
        R_plus = np.linalg.inv(R)
    elif not clear.any():
        R_plus = np.linalg.pinv(R)
    else:
        R_plus = np.empty_like(R)
        R_plus[clear], R_plus[~clear] = np.linalg.inv(R[clear]), np.linalg.pinv(R[~clear])
    return np.matmul(R_plus, Q.transpose(0, 2, 1))


def paper_fit(sp: StackedProblem, max_iter: int, tol: float, history=()) -> Fit:
    """:class:`~optcal.solvers.paper.PaperSolver` (``jacobian: nominal``) on ``K`` trials:
    ``x += pinv(J(x0)) (-r(x))`` with the relative-step and round-off stops, the growth test."""
    K = len(sp.Q)
    idx = np.arange(K)
    x = np.zeros((K, sp.n_x))
    r, J = sp.at_start()
    cost = 0.5 * _row_dot(r, r)
    run = _Run(K, sp.n_x, x, cost, history)
    r_at_x = np.full_like(r, np.nan)
    J_ok = np.repeat(_finite_rows(J[:1]), K) if sp.shared_poses else _finite_rows(J)
    finite = _finite_rows(r) & J_ok
    run.stop(idx, ~finite, Status.DIVERGED, "non-finite residual or Jacobian", 0)
    idx, x, r, cost = idx[finite], x[finite], r[finite], cost[finite]
    if sp.shared_poses:  # one factorization, K right-hand sides
        J_plus = np.broadcast_to(_pinv(J[:1]), (len(idx), sp.n_x, J.shape[1]))
    else:
        J_plus = _pinv(J[finite])
    fro = _norms(J_plus[:1].reshape(1, -1)) if sp.shared_poses else _norms(J_plus.reshape(len(idx), -1))
    roundoff = ROUNDOFF_MARGIN * fro * sp.roundoff[idx]
    cost0, best, growth = cost, cost.copy(), np.zeros(len(idx), dtype=int)
    for it in range(1, int(max_iter) + 1):
        if not len(idx):
            break
        dx = -np.matmul(J_plus, r[:, :, None])[:, :, 0]  # paper eq. 38, z = 0
        x = x + dx
        r = sp.residual(idx, x)
        cost = 0.5 * _row_dot(r, r)
        cost[~_finite_rows(r)] = np.inf
        run.record(idx, x, cost)
        r_at_x[idx] = r
        step = _norms(dx)
        run.nonfinite[idx[~np.isfinite(cost)]] = True
        keep = run.stop(idx, ~np.isfinite(cost), Status.DIVERGED, "non-finite cost", it, x)
        growth = np.where(cost > best * (1 + 1e-4) + 1e-14 * cost0, growth + 1, 0)
        best = np.minimum(best, cost)
        grew = keep & (growth >= GROWTH_LIMIT)
        keep &= run.stop(idx, grew, Status.DIVERGED, f"cost grew in {GROWTH_LIMIT} consecutive iterations; "
                         f"best iterate returned", it, run.best_x[idx])
        r_at_x[idx[grew]] = np.nan
        keep &= run.stop(idx, keep & _small_step(dx, x, tol), Status.CONVERGED, "relative step below tolerance",
                         it, x)
        keep &= run.stop(idx, keep & (step <= roundoff), Status.CONVERGED,
                         "step at the round-off level of the residual", it, x)
        idx, x, r, J_plus, roundoff, cost0, best, growth = _running(keep, idx, x, r, J_plus, roundoff, cost0,
                                                                    best, growth)
    run.stop(idx, np.ones(len(idx), bool), Status.MAX_ITERATIONS, f"{max_iter} iterations reached",
             int(max_iter), x)
    return run.fit(r_at_x)


def gauss_newton_fit(sp: StackedProblem, max_iter: int, tol: float, rcond: float, history=()) -> Fit:
    """:class:`~optcal.solvers.gauss_newton.GaussNewtonSolver` on ``K`` trials whose variables
    have full structural rank (``reduced``: no rank cap): truncated-SVD steps in the scaled
    coordinates ``z = x / s`` (:func:`truncated_svd_step`, per trial), Armijo backtracking."""
    K = len(sp.Q)
    s = sp.scales
    idx = np.arange(K)
    z = np.zeros((K, sp.n_x))
    r, J = sp.at_start()
    J = J * s
    run = _Run(K, sp.n_x, z * s, 0.5 * _row_dot(r, r), history)
    r_at_x = np.full_like(r, np.nan)
    r0 = _norms(r)
    for it in range(1, int(max_iter) + 1):
        if not len(idx):
            break
        keep = run.stop(idx, ~(_finite_rows(r) & _finite_rows(J)), Status.DIVERGED,
                        "non-finite residual or Jacobian", it - 1, z * s)
        g = _gradients(J, r)
        dz, singular = _gauss_newton_steps(J, r, rcond, keep, g)
        keep &= run.stop(idx, singular, Status.SOLVER_FAILURE, "singular step: zero Jacobian", it - 1, z * s)
        idx, z, r, J, dz, g, r0 = _running(keep, idx, z, r, J, dz, g, r0)
        if not len(idx):
            break
        cost = 0.5 * _row_dot(r, r)
        slope = _row_dot(g, dz)  # directional derivative of the cost
        # the last step (below tol, or at the round-off floor of the cost) needs no Jacobian after it
        r_norm = _norms(r)
        floor = _small_step(dz, z, np.sqrt(tol)) & (-slope <= r_norm * (sp.roundoff[idx] + EPS * r_norm))
        last = floor | _small_step(dz, z + dz, tol)
        r_new = np.empty_like(r)
        J_new = np.empty_like(J)
        if (~last).any():
            r_new[~last], J_new[~last] = sp.residual(idx[~last], (z[~last] + dz[~last]) * s, jacobian=True)
            J_new[~last] = J_new[~last] * s
        if last.any():
            r_new[last] = sp.residual(idx[last], (z[last] + dz[last]) * s)
        alpha, r_new, ok, last, flat = _backtrack(sp, idx, z, dz, cost, slope, r_new, last, tol)
        x_now = z * s
        if flat.any():  # no decrease along a last step: round-off; the iterate is within it
            run.record(idx[flat], x_now[flat], cost[flat])
            r_at_x[idx[flat]] = r[flat]
        keep = run.stop(idx, flat & floor, Status.CONVERGED, FLOOR_REASON, it, x_now)
        keep &= run.stop(idx, flat & ~floor, Status.CONVERGED, STEP_REASON, it, x_now)
        failed = keep & ~ok
        at_floor = failed & _small_step(dz, z, np.sqrt(tol))
        keep &= run.stop(idx, at_floor, Status.CONVERGED, "no decrease along the step at the round-off floor",
                         it - 1, x_now)
        keep &= run.stop(idx, failed & ~at_floor, Status.DIVERGED, "line search found no decrease", it - 1, x_now)
        idx, z, r_new, J_new, dz, r0, alpha, last, floor = _running(keep, idx, z, r_new, J_new, dz, r0, alpha,
                                                                    last, floor)
        z = z + alpha[:, None] * dz
        x = z * s
        r, J = r_new, J_new
        halved = ~last & (alpha != 1.0)
        if halved.any():  # the Jacobian at the accepted point
            r[halved], J[halved] = sp.residual(idx[halved], x[halved], jacobian=True)
            J[halved] = J[halved] * s
        run.record(idx, x, 0.5 * _row_dot(r, r))
        r_at_x[idx] = r
        keep = run.stop(idx, last & floor & (alpha == 1.0), Status.CONVERGED, FLOOR_REASON, it, x)
        keep &= run.stop(idx, keep & last, Status.CONVERGED, STEP_REASON, it, x)
        keep &= run.stop(idx, keep & (_norms(r) <= tol * r0), Status.CONVERGED,
                         "residual below tol * initial residual (round-off level)", it, x)
        idx, z, r, J, r0 = _running(keep, idx, z, r, J, r0)
    run.stop(idx, np.ones(len(idx), bool), Status.MAX_ITERATIONS, f"{max_iter} iterations reached",
             int(max_iter), z * s)
    return run.fit(r_at_x)


def _gradients(J, r):
    """``J^T r`` ``(K, n)`` of each trial (one stacked product)."""
    return np.matmul(J.transpose(0, 2, 1), r[:, :, None])[:, :, 0]


def _gauss_newton_steps(J, r, rcond, which, g=None):
    """:func:`truncated_svd_step` of the trials ``which`` ``(K,)`` (bool): ``dz`` ``(K, n)`` (0 for
    the others) and the mask of trials whose Jacobian is zero. ``J^T J`` and ``J^T r`` of all
    trials in two stacked products (``g``: the caller's :func:`_gradients`, which it also uses for
    the line search's slopes); a trial whose ``J^T J`` is well conditioned (LAPACK ``dpocon`` above
    :data:`NORMAL_EQUATIONS_RCOND`, :func:`truncated_svd_step`'s first test) takes the Cholesky solve,
    any other :func:`truncated_svd_step` itself (QR or truncated SVD)."""
    lapack = scipy.linalg.lapack
    K, m, n = J.shape
    dz = np.zeros((K, n))
    singular = np.zeros(K, dtype=bool)
    A = np.matmul(J.transpose(0, 2, 1), J)
    g = _gradients(J, r) if g is None else g
    anorm = np.abs(A).sum(axis=1).max(axis=1)
    for j in np.flatnonzero(which):
        if m >= n:
            c, info = lapack.dpotrf(A[j], lower=0)
            if info == 0:
                rc, info = lapack.dpocon(c, float(anorm[j]))
                if info == 0 and rc > NORMAL_EQUATIONS_RCOND:
                    dz[j] = -lapack.dpotrs(c, g[j], lower=0)[0]
                    continue
        step, _ = truncated_svd_step(J[j], r[j], rcond)
        if step is None:
            singular[j] = True
        else:
            dz[j] = step
    return dz, singular


def _backtrack(sp, idx, z, dz, cost, slope, r_new, last, tol):
    """Armijo backtracking of :class:`GaussNewtonSolver`: step lengths ``1, 1/2, ...``
    (:data:`MAX_HALVINGS` in all), the first with ``c(z + a dz) <= c(z) + ARMIJO_C a slope``; a
    length that fails while it is a last step (``last`` for the full step, then ``a dz`` below
    ``tol`` relative) ends the search with the current iterate (``flat``). The halved lengths of
    the trials that need them are evaluated a few at a time in one call (2, 4, then 8 per trial):
    the same values and the same outcome as one halving after the other.

    Returns
    -------
    alpha : ndarray, shape ``(k,)``
        Accepted length (1 where none).
    r_new : ndarray
        Residuals at the accepted points (rows replaced).
    ok, last, flat : ndarray of bool, shape ``(k,)``
        A length was accepted; it is a last step; the search ended on a failing last step.
    """
    s = sp.scales
    alpha = np.ones(len(idx))
    c_new = 0.5 * _row_dot(r_new, r_new)
    ok = np.isfinite(c_new) & (c_new <= cost + ARMIJO_C * alpha * slope)
    flat = ~ok & last
    bad = np.flatnonzero(~ok & ~last)
    tried, batch = 1, 2
    while len(bad) and tried < MAX_HALVINGS:
        n = min(batch, MAX_HALVINGS - tried)
        a = 0.5 ** np.arange(tried, tried + n)
        steps = a[None, :, None] * dz[bad, None, :]
        Z = z[bad, None, :] + steps
        R = sp.residual(np.repeat(idx[bad], n), Z.reshape(len(bad) * n, -1) * s).reshape(len(bad), n, -1)
        C = 0.5 * _row_dot(R, R)
        accept = np.isfinite(C) & (C <= cost[bad, None] + ARMIJO_C * a[None, :] * slope[bad, None])
        small = _small_step(steps, Z, tol)
        decided = accept | small
        found = decided.any(axis=1)
        first = decided.argmax(axis=1)
        for j in np.flatnonzero(found):
            b, t = bad[j], first[j]
            last[b] = small[j, t]
            if accept[j, t]:
                alpha[b], r_new[b], ok[b] = a[t], R[j, t], True
            else:
                flat[b] = True
        bad = bad[~found]
        tried, batch = tried + n, min(2 * batch, 8)
    return alpha, r_new, ok, last, flat


def finish(fit: Fit, layout, rows: int) -> Fit:
    """What :meth:`Solver.solve` adds to a solution (:func:`optcal.solvers.base.make_result`): a
    non-finite final iterate is replaced by the best recorded one (status ``diverged``); a
    converged fit far above the noise becomes ``local_minimum``
    (:func:`optcal.problem.noise.far_above_noise`). A study states no noise, so on position data
    that test is "median position error above ``LENGTH_CEILING * L``": fits whose median (computed
    for all at once, the same numbers) is at most that pass without the call. Returns ``fit``."""
    shim = SimpleNamespace(noise=NoiseModel(), layout=layout)
    converged = []
    for k in range(len(fit.x)):
        if fit.nonfinite[k] or not np.isfinite(fit.x[k].sum()):
            fit.x[k] = fit.best_x[k] if np.isfinite(fit.best_cost[k]) else 0.0
            fit.status[k] = Status.DIVERGED
            fit.reason[k] = f"{fit.reason[k]}; non-finite iterate, best iterate returned"
        elif fit.status[k] is Status.CONVERGED:
            converged.append(k)
    if not converged:
        return fit
    pos = np.linalg.norm(fit.r[converged].reshape(len(converged), -1, rows)[:, :, :3], axis=2)
    clear = np.median(pos, axis=1) <= LENGTH_CEILING * layout.robot.characteristic_length()
    for j in np.flatnonzero(~clear):
        k = converged[j]
        why = far_above_noise(shim, fit.x[k], (pos[j], None))
        if why is not None:
            fit.status[k], fit.reason[k] = Status.LOCAL_MINIMUM, f"{fit.reason[k]}; {why}"
    return fit
