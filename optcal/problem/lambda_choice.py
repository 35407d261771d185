"""Choice of the Tikhonov weight ``lam`` of the ``regularized`` / ``bounded`` formulations.

Both methods work on the problem **linearized at its start point** ``x0`` (the nominal robot)
in standard form: with ``S`` = :attr:`CalibrationProblem.regularization_scaling` (``(n_x,)``,
positive), ``J`` the data Jacobian ``(n_data, n_x)`` and ``r0`` the data residual at ``x0``,

.. code-block:: text

    minimize_y  ||A y - b||^2 + lam ||y||^2,   A = J S^{-1},  b = J x0 - r0,  y = S x

which is the Gauss-Newton step of ``1/2 ||r||^2 + 1/2 lam ||S x||^2``. Unregularized columns
(``S_k = 0``: the base/tool frames by default, nuisance parameters) are eliminated first: with
``Q_f`` an orthonormal basis of their columns' range, ``A`` and ``b`` are the other columns and
the right-hand side projected onto its orthogonal complement, and the ``n_f`` free columns
count as fitted parameters in the GCV trace (``trace(I - A_lam) = n_data - n_f - sum f_i``).
With the SVD
``A = U diag(s) V^T`` and ``beta = U^T b``, the filter factors ``f_i = s_i^2 / (s_i^2 + lam)``
give in closed form, for every ``lam`` of a log-spaced path:

* residual norm ``||A y_lam - b||`` (``sum ((1 - f_i) beta_i)^2 + ||b_perp||^2``);
* solution norm ``||S x_lam|| = ||y_lam||`` (``y_lam = sum f_i beta_i / s_i v_i``);
* GCV function ``G(lam) = n_data ||(I - A_lam) b||^2 / trace(I - A_lam)^2`` with the influence
  matrix ``A_lam = U diag(f) U^T`` (``trace(I - A_lam) = n_data - sum f_i``).

Methods:

* ``'gcv'`` (generalized cross-validation, Golub, Heath & Wahba 1979): ``lam`` minimizing
  ``G``; grid minimum refined by a bounded scalar search in ``log lam``;
* ``'lcurve'`` (Hansen): the corner of the L-curve ``(log ||A y - b||, log ||y||)``, the point
  of maximum (positive) curvature along the path, computed with derivatives in ``log lam``;
  stretches where the curve hardly moves (speed below 1 % of its maximum, typically the flat
  small-lambda end of a well-posed problem) are ignored, their curvature is round-off.

Noise-free data give ``G`` decreasing to the smallest ``lam`` of the path (no regularization is
needed); the path spans ``[1e-14, 1] * s_max^2``. A choice at the path's top is made again on the
path extended :data:`EXTEND_DECADES` decades higher (the cross-validated choice likewise extends its
grid downwards); a choice still at an end is flagged (``LambdaChoice.edge``) and warned about
(:func:`edge_warning`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import linalg
from ..errors import ProblemError
from .lambda_cv import (CV_FOLDS, CV_GRID, CV_RULE, EXTEND_DECADES, FRAMES_Z, ONE_SE,
                        cross_validated_lambda, edge_warning, one_se_choice)

METHODS = ("gcv", "lcurve")


@dataclass(frozen=True)
class LambdaCurve:
    """The regularization path of the linearized problem (arrays of shape ``(K,)``).

    Attributes
    ----------
    lam : ndarray
        Increasing Tikhonov weights.
    residual_norm : ndarray
        ``||A y_lam - b||`` (robot length unit, whitened).
    solution_norm : ndarray
        ``||S x_lam||``.
    gcv : ndarray
        ``G(lam)``.
    curvature : ndarray
        Signed curvature of the L-curve at each ``lam`` (NaN where the curve hardly moves).
    """

    lam: np.ndarray
    residual_norm: np.ndarray
    solution_norm: np.ndarray
    gcv: np.ndarray
    curvature: np.ndarray

    def to_dict(self) -> dict:
        return {k: [float(v) for v in getattr(self, k)]
                for k in ("lam", "residual_norm", "solution_norm", "gcv", "curvature")}


@dataclass(frozen=True)
class LambdaChoice:
    """The chosen weight (``float(choice)`` is ``lam``) and the curve it was read from.

    Attributes
    ----------
    lam : float
    method : {'gcv', 'lcurve'}
    curve : LambdaCurve
    edge : {None, 'lower', 'upper'}
        The end of the path the choice is at (:func:`choose_lambda_linear`), None inside it.
    """

    lam: float
    method: str
    curve: LambdaCurve
    edge: str | None = None

    def __float__(self) -> float:
        return float(self.lam)


class _Spectral:
    """SVD pieces of the standard-form problem, evaluated at any ``lam``."""

    def __init__(self, A, b, n_free: int = 0):
        A = np.asarray(A, dtype=float)
        b = np.asarray(b, dtype=float).reshape(-1)
        U, s, _ = np.linalg.svd(A, full_matrices=False)
        self.m = A.shape[0] - int(n_free)  # degrees of freedom left by the unregularized columns
        self.s2 = s * s
        self.s = s
        self.beta = U.T @ b
        self.perp2 = max(float(b @ b) - float(self.beta @ self.beta), 0.0)

    def filters(self, lam):
        lam = np.atleast_1d(np.asarray(lam, dtype=float))[:, None]
        return self.s2[None, :] / (self.s2[None, :] + lam)

    def evaluate(self, lam):
        """``(residual_norm, solution_norm, gcv)`` arrays for the weights ``lam`` ``(K,)``."""
        lam_col = np.atleast_1d(np.asarray(lam, dtype=float))[:, None]
        f = self.filters(lam)
        res2 = np.sum(((1.0 - f) * self.beta[None, :]) ** 2, axis=1) + self.perp2
        coef = self.s[None, :] * self.beta[None, :] / (self.s2[None, :] + lam_col)  # f beta / s
        sol = np.sqrt(np.sum(coef ** 2, axis=1))
        trace = self.m - np.sum(f, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            gcv = np.where(trace > 0, self.m * res2 / trace ** 2, np.inf)
        return np.sqrt(res2), sol, gcv


def _curvature(t, x, y, min_speed: float = 1e-2) -> np.ndarray:
    """Signed curvature of the plane curve ``(x(t), y(t))`` sampled at ``t`` ``(K,)``.

    NaN where the curve hardly moves (speed ``|(x', y')|`` below ``min_speed`` of its maximum:
    there the curvature only measures round-off, not the shape of the L) and when there are
    fewer than 3 samples.
    """
    if len(t) < 3:
        return np.full(len(t), np.nan)
    dx, dy = np.gradient(x, t), np.gradient(y, t)
    ddx, ddy = np.gradient(dx, t), np.gradient(dy, t)
    speed = np.hypot(dx, dy)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = (dx * ddy - ddx * dy) / speed ** 3
    ok = np.isfinite(k) & (speed >= min_speed * np.max(speed, initial=0.0)) & (speed > 0)
    return np.where(ok, k, np.nan)


def lambda_curve(A, b, lam=None, n_points: int = 241, n_free: int = 0) -> tuple[LambdaCurve, _Spectral]:
    """The regularization path of ``min ||A y - b||^2 + lam ||y||^2``.

    Parameters
    ----------
    A : array_like, shape ``(m, n)``
    b : array_like, shape ``(m,)``
    lam : array_like, shape ``(K,)``, optional
        Weights (default ``n_points`` log-spaced in ``[1e-14, 1] * s_max^2``).
    n_free : int
        Unregularized parameters eliminated from ``A`` (they reduce the GCV trace).

    Returns
    -------
    curve : LambdaCurve
    spectral : object
        The SVD pieces (for refining a choice).
    """
    sp = _Spectral(A, b, n_free)
    if lam is None:
        smax2 = float(sp.s2[0]) if len(sp.s2) and sp.s2[0] > 0 else 1.0
        lam = np.logspace(-14, 0, n_points) * smax2
    return _path(sp, lam), sp


def _path(sp: _Spectral, lam) -> LambdaCurve:
    """The :class:`LambdaCurve` at the weights ``lam`` ``(K,)`` from the SVD pieces ``sp``."""
    lam = np.asarray(lam, dtype=float)
    rn, sn, g = sp.evaluate(lam)
    with np.errstate(divide="ignore"):
        kappa = _curvature(np.log(lam), np.log(np.maximum(rn, 1e-300)), np.log(np.maximum(sn, 1e-300)))
    return LambdaCurve(lam, rn, sn, g, kappa)


def _pick(curve: LambdaCurve, sp: _Spectral, method: str) -> tuple[float, int]:
    """``(lam, k)``: the choice of ``method`` on ``curve`` and the index of the path point it is at."""
    from scipy.optimize import minimize_scalar

    t = np.log(curve.lam)
    if method == "lcurve":
        if not np.any(np.isfinite(curve.curvature)):  # a straight or degenerate curve: no corner
            raise ProblemError("lambda choice 'lcurve': the L-curve has no corner (residual and "
                               "solution norms do not vary with lambda); give lambda or use 'gcv'")
        k = int(np.nanargmax(curve.curvature))
        return float(curve.lam[k]), k
    k = int(np.argmin(curve.gcv))
    lo, hi = t[max(k - 1, 0)], t[min(k + 1, len(t) - 1)]
    if hi > lo:
        opt = minimize_scalar(lambda v: float(sp.evaluate(np.exp(v))[2][0]), bounds=(lo, hi),
                              method="bounded", options={"xatol": 1e-6})
        if opt.fun <= curve.gcv[k]:
            return float(np.exp(opt.x)), k
    return float(curve.lam[k]), k


def choose_lambda_linear(A, b, method: str = "gcv", n_free: int = 0, n_points: int = 241) -> LambdaChoice:
    """:class:`LambdaChoice` for the linear problem ``min ||A y - b||^2 + lam ||y||^2``.

    A choice at the top of the path (``s_max^2``) extends it by :data:`EXTEND_DECADES` decades at
    the same density and chooses again; the bottom (``1e-14 s_max^2``) is at round-off already
    (``lam = 0`` in effect). A choice still at an end has ``edge`` set (``'lower'`` / ``'upper'``).

    Parameters
    ----------
    A : array_like, shape ``(m, n)``
    b : array_like, shape ``(m,)``
    method : {'gcv', 'lcurve'}
    n_free : int
        Unregularized parameters eliminated from ``A`` (:func:`standard_form`).
    n_points : int
        Points of the default path (``[1e-14, 1] s_max^2``).
    """
    if method not in METHODS:
        raise ProblemError(f"lambda choice {method!r}: expected one of {', '.join(METHODS)}")
    curve, sp = lambda_curve(A, b, n_free=n_free, n_points=n_points)
    lam, k = _pick(curve, sp, method)
    if k == len(curve.lam) - 1:
        t = np.log10(curve.lam)
        step = (t[-1] - t[0]) / (len(t) - 1)
        extra = int(round(EXTEND_DECADES / step))
        curve = _path(sp, 10.0 ** (t[0] + step * np.arange(len(t) + extra)))  # the same SVD, a longer path
        lam, k = _pick(curve, sp, method)
    edge = "lower" if k == 0 else "upper" if k == len(curve.lam) - 1 else None
    return LambdaChoice(lam, method, curve, edge)


def standard_form(problem, x=None) -> tuple[np.ndarray, np.ndarray, int]:
    """``(A (n_data, n_reg), b (n_data,), n_free)`` of the module docstring at ``problem.x0``
    (or at ``x`` ``(n_x,)``: ``b = J x - r(x)``, the Gauss-Newton model there).

    ``A`` has the regularized columns (``S_k > 0``) only, with the range of the ``n_free``
    unregularized ones (``S_k = 0``) projected out of ``A`` and ``b``.

    Raises
    ------
    ProblemError
        A negative regularization scale, or no regularized parameter at all.
    """
    S = np.asarray(problem.regularization_scaling, dtype=float)
    names = problem.variable_layout.names
    if not np.all(S >= 0):
        bad = names[int(np.argmax(~(S >= 0)))]
        raise ProblemError(f"formulation {problem.kind}, field 'scaling', parameter '{bad}': the "
                           f"lambda choice needs a scale >= 0")
    reg = S > 0
    if not np.any(reg):
        raise ProblemError(f"formulation {problem.kind}: no regularized parameter (the base/tool "
                           f"frames are free); there is no lambda to choose")
    x0 = np.asarray(problem.x0 if x is None else x, dtype=float)
    r0, J = problem.data_residual_and_jacobian(x0)
    A, b = J[:, reg] / S[None, reg], J @ x0 - r0
    n_free = 0
    if not np.all(reg):
        Qf = linalg.orth(J[:, ~reg])
        n_free = Qf.shape[1]
        A, b = A - Qf @ (Qf.T @ A), b - Qf @ (Qf.T @ b)
    return A, b, n_free


def choose_lambda(problem, method: str = "gcv") -> LambdaChoice:
    """Choose ``lam`` for ``problem`` by GCV or the L-curve (see the module docstring).

    Called by :class:`~optcal.problem.CalibrationProblem` for ``Formulation(lam='gcv'|'lcurve')``
    (with the same problem at ``lam = 0``); ``float(result)`` is the weight.

    Parameters
    ----------
    problem : CalibrationProblem
    method : {'gcv', 'lcurve'}

    Returns
    -------
    LambdaChoice
        ``lam``, ``method`` and the :class:`LambdaCurve` (lambda path, residual norm, solution
        norm, GCV values, curvature) for plotting.
    """
    A, b, n_free = standard_form(problem)
    return choose_lambda_linear(A, b, method, n_free)


# ---- the MAP weight of stated tolerances (the cross-validated choice: lambda_cv) -------------

def prior_scaling(layout, length_tol: float, angle_tol: float) -> dict:
    """``{name: 1 / tolerance}`` of the joint parameters (internal units): ``S`` of the MAP reading
    ``1/2 ||r||^2 + 1/2 sigma^2 sum_k (dp_k / tol_k)^2``, frames left unregularized.

    Parameters
    ----------
    length_tol : float
        Standard deviation of a length error, robot length unit.
    angle_tol : float
        Standard deviation of an angle error, radians.
    """
    return {name: 1.0 / (angle_tol if layout.angle_mask[k] else length_tol)
            for k, name in enumerate(layout.names) if not layout.frame_mask[k]}


def residual_variance(problem, x) -> float:
    """Variance of one whitened data row at ``x``: ``||r||^2 / (n_data - n_x)`` (the ``lam`` of the
    MAP fit when the noise is not stated)."""
    r = problem.data_residual(x)
    return float(r @ r) / max(problem.n_data - problem.n_x, 1)


__all__ = ["CV_FOLDS", "CV_GRID", "CV_RULE", "EXTEND_DECADES", "FRAMES_Z", "LambdaChoice", "LambdaCurve", "METHODS",
           "ONE_SE", "choose_lambda", "choose_lambda_linear", "cross_validated_lambda", "edge_warning", "lambda_curve",
           "one_se_choice", "prior_scaling", "residual_variance", "standard_form"]
