"""``gauss-newton``: rank-revealing Gauss-Newton with a backtracking line search.

Iteration (in the scaled coordinates ``z`` of :class:`~optcal.solvers.space.ScaledSpace`,
``x = N z``, so length and angle columns are comparable and constraints are eliminated):

1. ``J_z = U S V^T`` (thin SVD); keep the ``k`` singular values ``s_j > rcond * s_1``
   (``rcond = 1e-9`` by default, option ``extra={'rcond': ...}``, the analysis' default rank
   tolerance): the truncated-SVD Gauss-Newton step ``dz = -V_k S_k^{-1} U_k^T r`` is the
   minimum-norm least-squares step on the identifiable subspace; directions below the
   tolerance (redundant parameters of ``full``) are not moved. When LAPACK's condition
   estimates show that no singular value is near the cut-off, the same step is computed by a
   Cholesky or QR solve (:func:`truncated_svd_step`), which is much cheaper. At most the rank
   the redundancy analysis found is kept (:func:`optcal.solvers.min_norm.rank_cap`): on
   ``full`` the redundant directions stay at zero even where a moved model makes them weakly
   identifiable (:mod:`optcal.solvers.min_norm`, issue 11).
2. Backtracking (Armijo, factor 1/2, ``c = 1e-4``) on ``1/2 ||r||^2`` with the current IRLS
   weights; up to 40 halvings.
3. Robust losses: the IRLS weights are refreshed after every step (:mod:`optcal.problem.robust`).

Stops: ``CONVERGED`` when ``||dz|| <= tol (||z|| + tol)``, or when the full step is below
``sqrt(tol)`` relative and the decrease it predicts is below the round-off of the cost
(:func:`at_roundoff_floor`: no later step could change the cost measurably, the criterion of a
cost tolerance at machine precision); such a last step, full or halved, is only evaluated for
its residual, and when it does not decrease the cost (round-off) the current iterate is
returned. Also ``CONVERGED`` when ``||r|| <= tol ||r_0||`` (an
exact fit down to round-off: the next step would be noise), or when the line search finds no
decrease while the step is already below ``sqrt(tol)`` relative (round-off floor);
``DIVERGED`` on a non-finite residual or Jacobian or a failed line search;
``SOLVER_FAILURE`` on a zero Jacobian (singular step); ``MAX_ITERATIONS`` otherwise.

Many problems at once (``batch``: reduced; :meth:`Solver.solve_batch`): the same iteration,
:meth:`GaussNewtonSolver._iterate`, on a stack of ``K`` problems (:mod:`optcal.solvers.batch`); a
single solve is the stack of one. A stack's steps come from :func:`stacked_steps` (``J^T J`` and
``J^T r`` in stacked products, the Cholesky solve where :func:`truncated_svd_step` takes it) and
its halvings are evaluated a few at a time (:func:`_backtrack`).
"""
from __future__ import annotations

import math

import numpy as np

from .. import linalg
from .base import Solver
from .batch import BatchRun, ManyProblems, OneProblem, OneRun, running
from .min_norm import DEFAULT_RCOND, minimum_norm_step, rank_cap, step_rcond
from .space import ScaledSpace, all_finite
from .status import Status, parse_extra

ARMIJO_C = 1e-4
MAX_HALVINGS = 40
EPS = np.finfo(float).eps


NORMAL_EQUATIONS_RCOND = 1e-10  # LAPACK reciprocal condition of J^T J for the Cholesky path
FULL_RANK_RCOND = 1e-6          # LAPACK 1-norm reciprocal condition of R for the triangular path


def truncated_svd_step(J, r, rcond: float, g=None):
    """Minimum-norm Gauss-Newton step on the numerically nonsingular part of ``J``.

    Three equivalent paths, from the cheapest, each taken only where it gives the same step:

    1. ``J^T J`` well conditioned (LAPACK ``dpocon`` estimate > 1e-10, i.e. ``cond(J) < ~1e5``):
       Cholesky solve of the normal equations (relative error ``~cond(J)^2 eps < 1e-6`` of the
       step, which Gauss-Newton corrects in the next iteration; no singular value is near the
       cut-off, so truncation would keep them all);
    2. ``J = Q R`` with ``R`` well conditioned (``dtrcon`` 1-norm estimate > ``max(1e-6, 1e3 rcond)``):
       ``-R^{-1} Q^T r``;
    3. otherwise the truncated SVD of ``R`` (or ``J``): keep the ``k`` singular values
       ``s_j > rcond s_1``, step ``-V_k S_k^{-1} U_k^T r``.

    Parameters
    ----------
    J : ndarray, shape ``(m, n)``
    r : ndarray, shape ``(m,)``
    rcond : float
        Relative singular-value cut-off.
    g : ndarray, shape ``(n,)``, optional
        ``J^T r`` when the caller has it.

    Returns
    -------
    step : ndarray, shape ``(n,)`` (``-J_k^+ r``), or None when ``J`` is zero
    rank : int
    """
    m, n = J.shape
    if m >= n:
        A = J.T @ J
        step = _normal_equations_step(A, J.T @ r if g is None else g, float(np.abs(A).sum(axis=0).max()))
        if step is not None:
            return step, n
    return _factored_step(J, r, rcond)


def _normal_equations_step(A, g, anorm: float):
    """Path 1 of :func:`truncated_svd_step`: ``-A^{-1} g`` by Cholesky when ``A = J^T J`` (1-norm
    ``anorm``) is well conditioned (``dpocon`` above :data:`NORMAL_EQUATIONS_RCOND`), else None."""
    lapack = linalg.lapack
    c, info = lapack.dpotrf(A, lower=0)
    if info == 0:
        rc, info = lapack.dpocon(c, anorm)
        if info == 0 and rc > NORMAL_EQUATIONS_RCOND:
            return -lapack.dpotrs(c, g, lower=0)[0]
    return None


def _factored_step(J, r, rcond: float):
    """Paths 2 and 3 of :func:`truncated_svd_step` (QR, then truncated SVD): ``(step, rank)``."""
    m, n = J.shape
    lapack = linalg.lapack
    if m > 2 * n:
        qtr, R = linalg.qr_multiply(J, r[None, :], mode="right")
        qtr = qtr.ravel()
        rc, info = lapack.dtrcon(R, norm="1", uplo="U", diag="N")
        if info == 0 and rc > max(FULL_RANK_RCOND, 1e3 * rcond) and np.isfinite(rc):
            return -linalg.solve_triangular(R, qtr, check_finite=False), n
        r, J = qtr, R
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    if s.size == 0 or s[0] == 0.0:
        return None, 0
    k = int(np.sum(s > rcond * s[0]))
    return -(Vt[:k].T @ ((U[:, :k].T @ r) / s[:k])), k


def at_roundoff_floor(sp, idx, r_norm, slope):
    """Whether the decrease ``-slope`` ``(= -g . dz)`` a step predicts is below the round-off of the
    cost ``1/2 ||r||^2`` at a residual of norm ``r_norm``, ``||r|| (rho + eps ||r||)`` with ``rho`` the
    round-off size of the data residual (:meth:`CalibrationProblem.roundoff_residual_norm`, computed
    once per problem): a line search along it can only compare noise, and no later step can change
    the cost measurably. Per problem ``idx`` of the stack ``sp`` (arrays ``(k,)``)."""
    return -slope <= r_norm * (sp.roundoffs(idx) + EPS * r_norm)


STEP_REASON = "relative step below tolerance"
FLOOR_REASON = "step at the round-off floor of the cost"
NONFINITE_REASON = "non-finite residual or Jacobian"
SINGULAR_REASON = "singular step: zero Jacobian"
BARE_REASONS = (NONFINITE_REASON, SINGULAR_REASON)
"""Outcomes whose :class:`Solution` carries no ``rank`` (no step was computed at that iterate)."""


class GaussNewtonSolver(Solver):
    """Truncated-SVD Gauss-Newton with line search (see the module docstring)."""

    name = "gauss-newton"
    supports = frozenset({"full", "reduced", "constrained", "regularized"})
    OPTIONS = {"rcond": (None, float)}  # None: min_norm.step_rcond
    batch = frozenset({"reduced"})  # full would need the rank cap of min_norm

    def _solve(self, problem, options, recorder):
        rcond = step_rcond(problem, parse_extra(self.name, options.extra, self.OPTIONS)["rcond"])
        space = ScaledSpace(problem)
        x0 = self.start(problem, options)
        run = OneRun(recorder, x0)
        _, _, rank = self._iterate(OneProblem(problem, x0, space), lambda *start: run, options, rcond)
        evaluated = None  # the residual and Jacobian at a converged x, for make_result (no constraints)
        if run.evaluated is not None and not problem.formulation.is_robust:
            Jx = space.unscale_jacobian(run.evaluated[1])
            evaluated = None if Jx is None else (run.evaluated[0], Jx)
        return run.solution(None if run.reason[0] in BARE_REASONS else {"rank": rank}, evaluated)

    def _solve_batch(self, stacked, options, history):
        """:meth:`_solve` on the ``K`` problems of ``stacked`` (``reduced``: full structural rank, no
        rank cap): steps by :func:`stacked_steps`, halvings evaluated a few at a time."""
        rcond = parse_extra(self.name, options.extra, self.OPTIONS)["rcond"] or DEFAULT_RCOND
        sp = ManyProblems(stacked)
        run, r_at_x, _ = self._iterate(sp, lambda X, cost: BatchRun(sp.K, sp.n_x, X, cost, history), options, rcond)
        return run.fit(r_at_x)

    def _iterate(self, sp, new_run, options, rcond):
        """The iteration on the stack ``sp`` (:mod:`optcal.solvers.batch`, scaled coordinates ``z``);
        ``new_run(x0, cost0)`` makes the run state. Returns the run, the data residuals
        at the final iterates ``(K, m)`` (None for one problem) and the rank of the last step."""
        max_iter, tol = int(options.max_iter), options.tol
        sqrt_tol = math.sqrt(tol)
        idx = np.arange(sp.K)
        z = sp.z0()
        robust = sp.robust
        rw = sp.weights(idx, sp.x_of(z)) if robust else None
        r, J = sp.start_z(rw)
        cap = None if sp.many or not all_finite(J) else rank_cap(sp.problem, J, rcond)
        x = sp.x_of(z)
        rr = sp.dots(r, r)  # ||r||^2 at the current iterates
        run = new_run(x, 0.5 * rr)
        r_at_x = np.full_like(r, np.nan) if sp.many else None
        r0 = sp.sqrt(rr)
        rank = 0
        for it in range(1, max_iter + 1):
            if not len(idx):
                break
            finite = sp.finite(r, J)
            if not sp.every(finite):
                keep = run.stop(idx, sp.no(finite), Status.DIVERGED, NONFINITE_REASON, it - 1, x)
                idx, z, x, r, J, r0, rw, rr = running(keep, idx, z, x, r, J, r0, rw, rr)
                if not len(idx):
                    break
            dz, singular, g, rank = _steps(sp, J, r, rcond, cap, rank)
            if sp.some(singular):
                keep = run.stop(idx, singular, Status.SOLVER_FAILURE, SINGULAR_REASON, it - 1, x)
                idx, z, x, r, J, dz, g, r0, rw, rr = running(keep, idx, z, x, r, J, dz, g, r0, rw, rr)
                if not len(idx):
                    break
            cost = 0.5 * rr
            slope = sp.dots(g, dz)  # directional derivative of the cost, <= 0
            # The full step is the usual case. It is the last one, and needs no Jacobian after it,
            # when it is below the tolerance or at the round-off floor of the cost (its predicted
            # decrease is below the cost's round-off while it is below sqrt(tol) relative).
            dz_norm = sp.norms(dz)  # (the relative step tests of small_step, the step's norm once)
            floor = dz_norm <= sqrt_tol * (sp.norms(z) + sqrt_tol)
            if sp.some(floor):
                floor = floor & at_roundoff_floor(sp, idx, sp.norms(r), slope)
            z_full = z + dz
            last = floor | (dz_norm <= tol * (sp.norms(z_full) + tol))
            r_new, J_new = _full_steps(sp, idx, z_full, rw, last, r, J)
            alpha, r_new, ok, last, flat = _backtrack(sp, idx, z, dz, cost, slope, r_new, last, tol, rw)
            if not sp.every(ok):  # (the usual case: every step taken, no stop to test)
                if sp.some(flat):  # no decrease along a last step: round-off; the iterate is within it
                    idx_f, x_f, r_f, cost_f = running(flat, idx, x, r, cost)
                    run.record(idx_f, x_f, sp.costs(idx_f, x_f, r_f, checked=False) if robust else cost_f)
                    if r_at_x is not None:
                        r_at_x[idx_f] = r_f
                    keep = run.stop(idx, flat & floor, Status.CONVERGED, FLOOR_REASON, it, x, evaluated=(r, J))
                    keep &= run.stop(idx, flat & sp.no(floor), Status.CONVERGED, STEP_REASON, it, x, evaluated=(r, J))
                else:
                    keep = sp.no(flat)
                failed = keep & sp.no(ok)
                if sp.some(failed):
                    at_floor = failed & sp.small_steps(dz, z, sqrt_tol)
                    keep &= run.stop(idx, at_floor, Status.CONVERGED,
                                     "no decrease along the step at the round-off floor", it - 1, x)
                    keep &= run.stop(idx, failed & sp.no(at_floor), Status.DIVERGED, "line search found no decrease",
                                     it - 1, x)
                idx, z, r_new, J_new, dz, r0, alpha, last, floor, rw = running(keep, idx, z, r_new, J_new, dz, r0,
                                                                            alpha, last, floor, rw)
                if not len(idx):
                    break
            step = sp.scaled(alpha, dz)
            z = z + step
            x = sp.x_of(z)
            r, J = r_new, J_new
            if robust and not sp.every(last):  # IRLS weights at the new iterate (one problem)
                rw = sp.weights(idx, x)
            again = sp.no(last) & ((alpha != 1.0) | robust)  # the Jacobian at the accepted point
            if sp.some(again):
                idx_a, z_a, rw_a = running(again, idx, z, rw)
                r_a, J_a = sp.residual_z(idx_a, z_a, rw_a, jacobian=True)
                r, J = _put(r, again, r_a), _put(J, again, J_a)
            rr = sp.dots(r, r)
            run.record_step(sp, idx, x, r, rr, step)
            if r_at_x is not None:
                r_at_x[idx] = r
            exact = sp.sqrt(rr) <= tol * r0  # an exact fit: the next step would be noise
            if sp.some(last | exact):
                keep = run.stop(idx, last & floor & (alpha == 1.0), Status.CONVERGED, FLOOR_REASON, it, x)
                keep &= run.stop(idx, keep & last, Status.CONVERGED, STEP_REASON, it, x)
                keep &= run.stop(idx, keep & exact, Status.CONVERGED,
                                 "residual below tol * initial residual (round-off level)", it, x, evaluated=(r, J))
                idx, z, x, r, J, r0, rw, rr = running(keep, idx, z, x, r, J, r0, rw, rr)
        if len(idx):
            run.stop(idx, sp.each(True, len(idx)), Status.MAX_ITERATIONS, f"{options.max_iter} iterations reached",
                     max_iter, x)
        return run, r_at_x, rank


def _rows(rw, where):
    """IRLS weights of the problems ``where`` (None without a robust loss)."""
    return None if rw is None else rw[where]


def _put(target, where, values):
    """``target`` with its rows ``where`` replaced by ``values``. With one problem (a scalar mask)
    the rows are ``values`` themselves, and so they are when the shapes differ: a single problem's
    full-row residual (a last step, a halving) and its blockwise-reduced one
    (:mod:`optcal.problem.reduction`) differ in length."""
    if isinstance(where, (bool, np.bool_)) or target.shape[1:] != values.shape[1:]:
        return values
    target[where] = values
    return target


def _full_steps(sp, idx, Z, rw, last, r, J):
    """Residuals at the full steps ``Z`` ``(k, n_z)``, with their Jacobians where the step is not a
    last one (a last one is evaluated for its residual only). Returns ``r_new``, ``J_new``."""
    if not sp.many:  # one problem: one evaluation
        return (sp.residual_z(idx, Z, rw), None) if last else sp.residual_z(idx, Z, rw, jacobian=True)
    r_new, J_new = np.empty_like(r), np.empty_like(J)
    if (~last).any():
        r_a, J_a = sp.residual_z(idx[~last], Z[~last], _rows(rw, ~last), jacobian=True)
        r_new, J_new = _put(r_new, ~last, r_a), _put(J_new, ~last, J_a)
    if last.any():
        r_new = _put(r_new, last, sp.residual_z(idx[last], Z[last], _rows(rw, last)))
    return r_new, J_new


def _steps(sp, J, r, rcond, cap, rank):
    """Gauss-Newton steps of the stack ``sp``: ``dz`` ``(k, n_z)``, the mask of zero Jacobians, the
    gradients ``J^T r`` ``(k, n_z)`` and the rank of the step (one problem; else ``rank`` unchanged).
    Many problems: :func:`stacked_steps`; one: :func:`truncated_svd_step`, or with a rank cap
    :func:`~optcal.solvers.min_norm.minimum_norm_step`."""
    if sp.many:
        g = stacked_gradients(J, r)
        dz, singular = stacked_steps(J, r, rcond, np.ones(len(J), bool), g)
        return dz, singular, g, rank
    g = J.T @ r
    if cap is None:
        dz, rank = truncated_svd_step(J, r, rcond, g)
    else:
        dz, rank = minimum_norm_step(J=J, r=r, rcond=rcond, rank=cap)
    if dz is None:
        return np.zeros(J.shape[1]), True, np.zeros(J.shape[1]), rank
    return dz, False, g, rank


def stacked_gradients(J, r):
    """``J^T r`` ``(K, n)`` of each trial (one stacked product)."""
    return np.matmul(J.transpose(0, 2, 1), r[:, :, None])[:, :, 0]


def stacked_steps(J, r, rcond, which, g=None):
    """:func:`truncated_svd_step` of the trials ``which`` ``(K,)`` (bool): ``dz`` ``(K, n)`` (0 for
    the others) and the mask of trials whose Jacobian is zero. ``J^T J`` and ``J^T r`` of all
    trials in two stacked products (``g``: the caller's :func:`stacked_gradients`, which it also uses for
    the line search's slopes); a trial whose ``J^T J`` is well conditioned (LAPACK ``dpocon`` above
    :data:`NORMAL_EQUATIONS_RCOND`, :func:`truncated_svd_step`'s first test) takes the Cholesky solve,
    any other goes to its QR or truncated SVD paths (:func:`_factored_step`)."""
    K, m, n = J.shape
    dz = np.zeros((K, n))
    singular = np.zeros(K, dtype=bool)
    A = np.matmul(J.transpose(0, 2, 1), J)
    g = stacked_gradients(J, r) if g is None else g
    anorm = np.abs(A).sum(axis=1).max(axis=1)
    for j in np.flatnonzero(which):
        if m >= n:
            step = _normal_equations_step(A[j], g[j], float(anorm[j]))
            if step is not None:
                dz[j] = step
                continue
        step, _ = _factored_step(J[j], r[j], rcond)  # (the Cholesky path failed on A[j]: not again)
        if step is None:
            singular[j] = True
        else:
            dz[j] = step
    return dz, singular


def _backtrack(sp, idx, z, dz, cost, slope, r_new, last, tol, rw):
    """Armijo backtracking on the stack ``sp``: step lengths ``1, 1/2, ...``
    (:data:`MAX_HALVINGS` in all), the first with ``c(z + a dz) <= c(z) + ARMIJO_C a slope``; a
    length that fails while it is a last step (``last`` for the full step, then ``a dz`` below
    ``tol`` relative) ends the search with the current iterate (``flat``). The halved lengths of
    the problems that need them are evaluated ``sp.halvings`` at a time in one call (a stack of
    many: 2, 4, then 8 per problem; one problem: one after the other): the same values and the
    same outcome as one halving after the other.

    Returns
    -------
    alpha : ndarray, shape ``(k,)``
        Accepted length (1 where none).
    r_new : ndarray
        Residuals at the accepted points (rows replaced).
    ok, last, flat : ndarray of bool, shape ``(k,)``
        A length was accepted; it is a last step; the search ended on a failing last step.
    (One problem, :class:`~optcal.solvers.batch.OneProblem`: ``alpha``, ``ok``, ``last`` and
    ``flat`` are scalars, as its ``cost``, ``slope`` and ``last`` are.)
    """
    c_new = 0.5 * sp.dots(r_new, r_new)
    if not sp.many and math.isfinite(c_new) and c_new <= cost + ARMIJO_C * slope:
        return 1.0, r_new, True, last, False  # one problem, full step taken
    alpha = np.ones(len(idx))
    c_new, cost, slope, last = sp.vector(c_new), sp.vector(cost), sp.vector(slope), sp.vector(last)
    if not sp.many:  # one problem's arrays as a stack of one
        z, dz, r_new, rw = z[None], dz[None], r_new[None], None if rw is None else rw[None]
    ok = np.isfinite(c_new) & (c_new <= cost + ARMIJO_C * alpha * slope)
    flat = ~ok & last
    bad = np.flatnonzero(~ok & ~last)
    tried, (batch, most) = 1, sp.halvings
    while len(bad) and tried < MAX_HALVINGS:
        n = min(batch, MAX_HALVINGS - tried)
        a = 0.5 ** np.arange(tried, tried + n)
        steps = a[None, :, None] * dz[bad, None, :]
        Z = z[bad, None, :] + steps
        w = None if rw is None else np.repeat(rw[bad], n, axis=0)
        R = sp.residual_z(np.repeat(idx[bad], n), Z.reshape(len(bad) * n, -1), w).reshape(len(bad), n, -1)
        C = 0.5 * sp.dots(R, R)
        accept = np.isfinite(C) & (C <= cost[bad, None] + ARMIJO_C * a[None, :] * slope[bad, None])
        small = sp.small_steps(steps, Z, tol)
        decided = accept | small
        found = decided.any(axis=1)
        first = decided.argmax(axis=1)
        for j in np.flatnonzero(found):
            b, t = bad[j], first[j]
            last[b] = small[j, t]
            if accept[j, t]:
                alpha[b], ok[b] = a[t], True
                r_new = _put(r_new, [b], R[j, t][None])
            else:
                flat[b] = True
        bad = bad[~found]
        tried, batch = tried + n, min(2 * batch, most)
    return sp.lanes(alpha), r_new if sp.many else r_new[0], sp.lanes(ok), sp.lanes(last), sp.lanes(flat)
