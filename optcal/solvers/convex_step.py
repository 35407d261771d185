"""Sequential convex programming (SCP) shared by the ``cvxpy`` and ``clarabel`` back ends.

Each iteration linearizes the residual at ``x`` and solves one convex QP for the scaled step
``u`` ``(n_x,)`` (``dx = column_scales * u``, so every entry of ``u`` is in length units):

.. code-block:: text

    minimize_u   1/2 ||r + A u||^2 + 1/2 mu ||u||^2          A = J diag(column_scales)
    subject to   E u = e                                     E = C diag(cs), e = -C x   (zero cone)
                 lb <= u <= ub                               (lower - x)/cs, (upper - x)/cs
                 ||u||_inf <= radius   or   ||u||_2 <= radius   (trust region)

``r``, ``J`` are :meth:`CalibrationProblem.residual_and_jacobian` (regularization rows
``sqrt(lam) S x`` included, robust IRLS weights refreshed after every accepted step). ``mu`` is
a tiny proximal weight (``proximal`` x the mean diagonal of ``A^T A``, default 1e-10) that makes
the QP strictly convex, so rank-deficient formulations (``full``, ``bounded``) get the
minimum-change step instead of an arbitrary point of the optimal face. The QP is handed to the
back end as a :class:`StepQP` ``1/2 v^T H v + g^T v`` in normalized variables ``v = u / unit``
with an objective of order one (:func:`linearize`), so the QP solvers' absolute tolerances do
not limit the accuracy of the tiny steps near convergence. Iterates are projected on
``C x = 0`` and clipped into the bounds (:func:`feasible_point`), so the constraints hold
exactly, not only to the QP tolerance.

Trust-region control (:class:`ConvexStepSolver`): ``rho`` = actual / predicted reduction of
``1/2 ||r||^2`` (prediction from the Gauss-Newton model, without ``mu``). Accept when
``rho > eta`` (1e-4); shrink the radius to ``||u||_t / 4`` when ``rho < 1/4``; double it (up
to ``max_radius``) when ``rho > 3/4`` and the step reached the boundary; after other accepted
steps cap it at ``10 ||u||_t``, so the QP's constraints stay at the scale of the steps (an
interior-point QP solver is accurate relative to that scale; converging steps then stay
accurate down to round-off).

Stopping (``SolveOptions.tol``, extra ``gtol``):

* CONVERGED when an accepted step has ``||u|| <= tol (||x / cs|| + tol)``, or its actual
  decrease is ``<= tol * cost``, or the projected gradient (bounds: the components pushing
  into an active bound removed; equalities: projected on ``null(E)``) has
  ``||.||_inf <= gtol`` (default 1e-10), or the predicted reduction is at the round-off level,
  or below ``tol * cost`` for a step inside the trust region;
* CONVERGED also when the radius has collapsed to round-off (``1e-15 (1 + ||x / cs||)``):
  with exact Jacobians this only happens once no decrease is representable;
* MAX_ITERATIONS after ``max_iter`` QPs (accepted or not);
* a QP failure ends with the back end's mapped status (:attr:`Solver.STATUS_MAP` of the native
  QP status) and the current (best) iterate.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..problem.formulation import KINDS
from .base import Solver
from .result import Solution
from .status import Status, parse_extra

TRUST_NORMS = ("box", "2")
#: Clarabel accuracy used by both back ends (the same QP gives the same step).
CLARABEL_SETTINGS = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10, "max_iter": 200}


@dataclass(frozen=True, eq=False)
class StepQP:
    """One SCP step in normalized variables ``v = u / unit``:
    ``minimize 1/2 v^T H v + g^T v`` s.t. ``E v = e``, ``lb <= v <= ub``, trust region.

    Attributes
    ----------
    H : ndarray, shape ``(n, n)``
        Symmetric positive definite, entries O(1).
    g : ndarray, shape ``(n,)``
    E : ndarray, shape ``(k, n)``
    e : ndarray, shape ``(k,)``
    lb, ub : ndarray, shape ``(n,)``
        Bounds from the box bounds (``-inf`` / ``inf`` where none; ``lb <= 0 <= ub``).
    radius : float
        Trust-region radius in ``v`` (``radius_u / unit``, at least 1 up to round-off).
    norm : {'box', '2'}
        Trust-region norm (``'box'``: infinity norm, merged into the bounds).
    unit : float
        Length of one ``v`` unit in ``u`` (length units): ``u = unit * v``.
    """

    H: np.ndarray
    g: np.ndarray
    E: np.ndarray
    e: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    radius: float
    norm: str
    unit: float = 1.0

    @property
    def n(self) -> int:
        return int(self.g.shape[0])

    @property
    def bounded(self) -> np.ndarray:
        """Mask ``(n,)`` of the entries with a finite bound (on either side)."""
        return np.isfinite(self.lb) | np.isfinite(self.ub)

    def box(self) -> tuple[np.ndarray, np.ndarray]:
        """Finite ``(lo, hi)`` ``(n,)``: box trust region merged with the bounds (``norm='box'``),
        else the bounds with ``+-1e20`` for absent sides (only the :attr:`bounded` entries used)."""
        if self.norm == "box":
            return np.maximum(self.lb, -self.radius), np.minimum(self.ub, self.radius)
        return np.where(np.isfinite(self.lb), self.lb, -1e20), np.where(np.isfinite(self.ub), self.ub, 1e20)

    def structure(self) -> tuple:
        """Hashable sparsity / cone structure (what a cached model depends on)."""
        mask = tuple(bool(b) for b in self.bounded) if self.norm == "2" else ()
        return (self.n, int(self.E.shape[0]), self.norm, mask)

    def objective(self, v) -> float:
        v = np.asarray(v, dtype=float)
        return float(0.5 * v @ self.H @ v + self.g @ v)

    def factor(self) -> np.ndarray:
        """``F`` ``(n, n)`` with ``F^T F = H`` (Cholesky; symmetric square root if semidefinite)."""
        try:
            return np.linalg.cholesky(self.H).T
        except np.linalg.LinAlgError:
            w, V = np.linalg.eigh(self.H)
            return np.sqrt(np.clip(w, 0.0, None))[:, None] * V.T


def linearize(problem, x, robust_weights, radius: float, norm: str, proximal: float):
    """The :class:`StepQP` at ``x`` and the unnormalized model pieces.

    In the step ``u`` (length units) the QP is ``1/2 u^T H_u u + g_u^T u`` with
    ``H_u = A^T A + mu I``, ``g_u = A^T r``. It is handed over in ``v = u / unit`` with
    ``unit = min(radius, ||H_u^{-1} g_u||_inf)`` (the trust radius or the unconstrained step,
    whichever is smaller) and divided by ``max(|diag H_v|, |g_v|)``, so that the QP solver sees
    a solution and an objective of order one even when the steps are tiny (absolute QP
    tolerances then do not limit the accuracy of the step).

    Parameters
    ----------
    problem : CalibrationProblem
    x : ndarray, shape ``(n_x,)``
    robust_weights : ndarray, shape ``(M,)``, or None
    radius : float
        Trust radius (length units).
    norm : {'box', '2'}
    proximal : float
        Relative proximal weight (``mu = proximal * mean(diag(A^T A))``).

    Returns
    -------
    qp : StepQP
    A : ndarray, shape ``(n_rows, n_x)``
        Scaled Jacobian ``J diag(column_scales)``.
    r : ndarray, shape ``(n_rows,)``
    """
    cs = problem.column_scales
    r, J = problem.residual_and_jacobian(x, robust_weights)
    A = J * cs[None, :]
    H0 = A.T @ A
    sigma = float(np.mean(np.diag(H0)))
    if not (np.isfinite(sigma) and sigma > 0):
        sigma = 1.0
    Hu = H0 + proximal * sigma * np.eye(len(x))
    Hu = 0.5 * (Hu + Hu.T)
    gu = A.T @ r
    try:
        newton = float(np.max(np.abs(np.linalg.solve(Hu, gu)), initial=0.0))
    except np.linalg.LinAlgError:
        newton = np.inf
    unit = min(float(radius), newton) if np.isfinite(newton) and newton > 0 else float(radius)
    unit = unit if unit > 0 else 1.0
    Hv, gv = Hu * unit ** 2, gu * unit
    c = max(float(np.max(np.abs(np.diag(Hv)))), float(np.max(np.abs(gv), initial=0.0)), 1e-300)
    C = problem.constraint_matrix
    with np.errstate(invalid="ignore"):
        lb = np.minimum((problem.lower - x) / cs, 0.0) / unit
        ub = np.maximum((problem.upper - x) / cs, 0.0) / unit
    qp = StepQP(H=Hv / c, g=gv / c, E=C * cs[None, :] * unit, e=-(C @ x), lb=lb, ub=ub,
                radius=float(radius) / unit, norm=norm, unit=unit)
    return qp, A, r


def projected_gradient(problem, x, A, r, tol: float = 1e-12) -> np.ndarray:
    """First-order optimality measure ``(n_x,)`` at ``x`` (gradient ``A^T r`` in length units).

    Components at an active bound (within ``tol (1 + |x|)``) that point out of the feasible set
    are zeroed, then the vector is projected on the null space of ``C diag(column_scales)``.
    """
    g = A.T @ r
    slack = tol * (1.0 + np.abs(x))
    at_lo = x - problem.lower <= slack
    at_hi = problem.upper - x <= slack
    g = np.where((at_lo & (g > 0)) | (at_hi & (g < 0)), 0.0, g)
    if problem.has_constraints:
        E = problem.constraint_matrix * problem.column_scales[None, :]
        g = g - E.T @ np.linalg.lstsq(E @ E.T, E @ g, rcond=None)[0]
    return g


def predicted_reduction(A, r, u) -> float:
    """Gauss-Newton model decrease ``1/2||r||^2 - 1/2||r + A u||^2`` (no proximal term)."""
    Au = A @ u
    return float(-(r @ Au) - 0.5 * Au @ Au)


def _norm(u, norm: str) -> float:
    return float(np.max(np.abs(u))) if norm == "box" else float(np.linalg.norm(u))


def feasible_point(problem, x) -> np.ndarray:
    """``x`` projected on ``C x = 0`` (null space) and clipped into the bounds ``(n_x,)``.

    Applied to the start and to every trial point, so the iterates satisfy the constraints
    exactly (the QP solvers only to their tolerance).
    """
    x = np.asarray(x, dtype=float)
    if problem.has_constraints:
        N = problem.nullspace
        x = N @ (N.T @ x)
    return np.clip(x, problem.lower, problem.upper)


class ConvexStepSolver(Solver):
    """Trust-region SCP over :class:`StepQP` s (see the module docstring).

    Subclasses set ``name``, ``requires``, ``STATUS_MAP`` (native QP status -> Status; a step
    is used when the mapped status is CONVERGED), ``QP_OPTIONS`` (their own extra options) and
    implement :meth:`make_step_solver`.

    Extra options (``SolveOptions.extra``), common
    ----------------------------------------------
    trust_region : {'box', '2'}
        Infinity-norm box (default) or Euclidean ball (second-order cone).
    radius : float
        Initial radius, length units (default ``0.1 L``, ``L`` the characteristic length).
    max_radius : float
        Default ``1000 * radius``.
    gtol : float
        Projected-gradient tolerance (default 1e-10).
    proximal : float
        Relative proximal weight ``mu`` (default 1e-10): directions whose curvature is below
        about ``1e-10`` of the mean are treated as (numerically) redundant and barely moved.
    """

    supports = frozenset(KINDS)
    robust = True
    COMMON_OPTIONS = {"trust_region": ("box", TRUST_NORMS), "radius": (None, float),
                      "max_radius": (None, float), "gtol": (1e-10, float), "proximal": (1e-10, float)}
    QP_OPTIONS: dict = {}
    ETA = 1e-4

    def settings(self, problem, options) -> dict:
        """Validated extra options (common ones and :attr:`QP_OPTIONS`), defaults filled in."""
        s = parse_extra(self.name, options.extra, {**self.COMMON_OPTIONS, **self.QP_OPTIONS})
        if s["radius"] is None:
            L = float(problem.layout.robot.characteristic_length())
            s["radius"] = 0.1 * L if L > 0 else 1.0
        if s["max_radius"] is None:
            s["max_radius"] = 1000.0 * s["radius"]
        return s

    def make_step_solver(self, settings: dict):
        """A callable ``solve(qp: StepQP) -> (v (n,) or None, native status str, qp iterations)``."""
        raise NotImplementedError

    def _solve(self, problem, options, recorder):
        st = self.settings(problem, options)
        solve_qp = self.make_step_solver(st)
        norm, tol = st["trust_region"], float(options.tol)
        cs = problem.column_scales
        robust = problem.formulation.is_robust
        x = feasible_point(problem, self.start(problem, options))
        w = problem.robust_weights(x) if robust else None
        obj = problem.objective(x, w)
        radius = st["radius"]
        qp_iters = 0
        for it in range(1, int(options.max_iter) + 1):
            qp, A, r = linearize(problem, x, w, radius, norm, st["proximal"])
            if np.max(np.abs(projected_gradient(problem, x, A, r)), initial=0.0) <= st["gtol"]:
                return self._done(x, Status.CONVERGED, "projected gradient below gtol", it - 1, qp_iters)
            v, native, n_qp = solve_qp(qp)
            qp_iters += int(n_qp)
            status = self.map_status(native)
            if v is None or status is not Status.CONVERGED or not np.all(np.isfinite(v)):
                st_out = status if status is not Status.CONVERGED else Status.SOLVER_FAILURE
                return self._done(x, st_out, f"QP step {it}: {self.name} status {native}", it - 1,
                                  qp_iters, native)
            u = qp.unit * v
            pred = predicted_reduction(A, r, u)
            step = _norm(u, norm)
            if pred <= 1e-15 * max(obj, np.finfo(float).tiny):
                recorder.record(x, problem.cost(x), 0.0)
                return self._done(x, Status.CONVERGED, "predicted reduction at round-off level", it,
                                  qp_iters, native)
            if pred <= tol * obj and step < 0.99 * radius:
                # an interior step (not cut by the trust region) of the model predicts less than
                # tol: x is stationary to tol; the actual change would be round-off, and the
                # QPs of ever smaller trust regions that a rejection leads to can fail
                recorder.record(x, problem.cost(x), 0.0)
                return self._done(x, Status.CONVERGED, "predicted reduction below tolerance", it,
                                  qp_iters, native)
            x_new = feasible_point(problem, x + cs * u)  # QP feasibility is only to its tolerance
            obj_new = problem.objective(x_new, w)
            actual = obj - obj_new
            rho = actual / pred if np.isfinite(obj_new) else -np.inf
            accepted = rho > self.ETA
            if rho < 0.25:
                radius = 0.25 * step
            elif rho > 0.75 and step >= 0.99 * radius:
                radius = min(2.0 * radius, st["max_radius"])
            elif accepted:  # keep the QP's box at the scale of the steps (interior-point accuracy)
                radius = min(radius, max(10.0 * step, 1e-300))
            if accepted:
                obj_old, x = obj, x_new
                if robust:
                    w = problem.robust_weights(x)
                obj = problem.objective(x, w)
            recorder.record(x, problem.cost(x), float(np.linalg.norm(u)) if accepted else 0.0)
            if accepted:
                if np.linalg.norm(u) <= tol * (np.linalg.norm(x / cs) + tol):
                    return self._done(x, Status.CONVERGED, "step below tolerance", it, qp_iters, native)
                if actual <= tol * obj_old:
                    return self._done(x, Status.CONVERGED, "relative cost decrease below tolerance", it,
                                      qp_iters, native)
            if radius <= 1e-15 * (1.0 + np.linalg.norm(x / cs)):
                return self._done(x, Status.CONVERGED, "trust region collapsed (no further decrease "
                                  "at round-off level)", it, qp_iters, native)
        return self._done(x, Status.MAX_ITERATIONS, f"{options.max_iter} iterations", int(options.max_iter),
                          qp_iters)

    @staticmethod
    def _done(x, status, reason, iterations, qp_iters, native=None) -> Solution:
        return Solution(np.array(x, dtype=float), status, reason, iterations,
                        {"qp_iterations": int(qp_iters), "last_qp_status": native})

