"""Model error: the part of a held-out position error that the noise and the parameter
covariance do not explain, estimated from the calibration data alone (docs/uncertainty.md).

Leave-one-out without refits. The linearized estimator of :mod:`optcal.problem.uncertainty`
``dx = G v`` gives the hat matrix ``H = J G`` of the whitened data rows; its diagonal block
``H_ii`` ``(rows, rows)`` of pose ``i`` turns the residual ``e_i`` into the residual pose ``i``
would have if it had been left out of the fit, ``e_(i) = (I - H_ii)^-1 e_i`` (exact for linear
least squares and for Tikhonov, e.g. Hastie, Tibshirani & Friedman, "The Elements of Statistical
Learning", 2nd ed., eq. 7.52, here blockwise). Under the noise model ``Sigma_v`` (block diagonal,
``D_i`` per pose)

    ``Cov(e_(i)) = (I - H_ii)^-1 [D_i - H_ii D_i - D_i H_ii^T + J_i Cov(x) J_i^T] (I - H_ii)^-T``

(the same linear algebra; ``G D G^T = Cov(x)``; for a regularized fit ``Cov(x)`` is its mean
squared error :attr:`~optcal.problem.uncertainty.Uncertainty.mse`, since ``e_i`` holds
``J_i`` times the shrinkage bias as well). On a real arm the leave-one-out errors exceed
this: the rigid model leaves pose-dependent errors (joint compliance, gear and encoder errors,
marker or camera distortion) that the fit partly absorbs and that a new pose shows in full. The
model error ``tau`` (robot length unit per position component) is the isotropic variance added
to the prediction so that the leave-one-out errors are, on average, as large as predicted:

    ``mean_i e_(i)^T (C_(i) + tau^2 I)^-1 e_(i) = 3``      (``tau = 0`` when already below)

with ``e_(i)``, ``C_(i)`` the position parts (unwhitened). The prediction at a new pose is then
``J_p Cov(x) J_p^T + Sigma_noise + tau^2 I``
(:func:`optcal.problem.uncertainty.predicted_position_covariance`).

**Tails.** ``tau`` matches the mean of ``z_i = e_(i)^T C_i^-1 e_(i)``, not its spread. On a real arm
the error's size varies from pose to pose beyond what ``C_i`` predicts (a few poses of the UR10e
camera set are 1.7-2.5 times their predicted standard deviation in most models): ``z`` then has a
heavier tail than ``chi2_3`` and fewer than 95 % of new errors fall inside ``z <= chi2_3(0.95)``
although the mean is right. The Gaussian scale mixture that models such a spread is the
multivariate Student t: with covariance ``C`` and ``nu > 2`` degrees of freedom
``z nu / (3 (nu - 2))`` follows ``F(3, nu)``. :func:`estimate_tail_dof` fits ``nu`` to the same
leave-one-out ``z`` by maximum likelihood (``inf``, the Gaussian, when no finite ``nu`` is more
likely); :func:`ellipsoid_radius` is the 95 % radius of that distribution, ``3 (nu - 2) / nu
F_{3,nu}(0.95)`` (``chi2_3(0.95) = 7.815`` for ``nu = inf``, at most 9.9). The covariance, hence the
mean NEES, is unchanged.

**Estimated scale.** The noise and ``tau`` are estimated from the fit's residuals, ``d`` degrees of
freedom (the position rows' redundancy number, ``rows - rank`` for position data,
:attr:`~optcal.problem.uncertainty.Uncertainty.residual_dof`), so a new error's covariance is known
up to a common scale ``u = (d - 2) / chi2_d`` (mean 1): the error is a Student t of ``d`` degrees
of freedom, whose covariance is ``d / (d - 2)`` times the plug-in one
(:attr:`~optcal.problem.uncertainty.Uncertainty.scale_factor`, in every predicted covariance) and
whose 95 % ellipsoid is ``e^T C^-1 e <= 3 (d - 2) / d F_{3,d}(0.95)`` in that covariance - the
prediction region of linear regression with an estimated variance (Seber & Lee, "Linear
Regression Analysis", 2nd ed., 2003, section 5.3). With the pose-to-pose tails as well
(``z = u w chi2_3``, ``w`` the t's scale, independent), :func:`ellipsoid_radius` integrates over
``u``. ``tau`` solves its equation with the plug-in covariance; the tails ``nu`` are fitted to
the leave-one-out ``z`` of the plug-in covariance (their common scale is the same draw of ``u``
for all of them).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .formulation_terms import whitening

CHI2_3_95 = 7.814727903251179
"""95 % quantile of the chi-square distribution with 3 degrees of freedom (``scipy.stats.chi2.ppf(0.95,
3)``, a constant here so that the Gaussian case loads no scipy.stats)."""

NEES_TARGET = 3.0
"""Mean normalized squared error of a calibrated 3-d position prediction."""

TAIL_DOF_GRID = 2.0 + np.logspace(-1, 3, 161)
"""Degrees of freedom tried by :func:`estimate_tail_dof` (``2.1 .. 1002``, log-spaced excess over 2)."""

LOO_POSES = 2000
"""At most this many poses (evenly spaced in file order) enter the model-error estimate: each
pose's leave-one-out residual is exact from the whole fit's hat matrix, and a scalar needs no
more (keeps a 10^6-pose identification linear and cheap)."""


def _sampled(problem):
    """``(problem on at most LOO_POSES of its poses, their indices)``: the same formulation,
    weights, frames and analysis (the whole fit's estimator is used on them)."""
    m = problem.n_poses
    if m <= LOO_POSES:
        return problem, np.arange(m)
    idx = np.unique(np.linspace(0, m - 1, LOO_POSES).round().astype(int))
    f = problem.formulation
    if f.lambda_method is not None:
        f = dataclasses.replace(f, lam=problem.lam)
    sub = type(problem)(problem.layout, problem.measurements.subset(idx), problem.measure, f,
                        backend=problem.backend_name, rotation_scale=problem.rotation_scale,
                        analysis=problem.analysis, noise=problem.noise, start=problem.frame_start)
    return sub, idx


def loo_position_errors(problem, x, unc) -> tuple:
    """Leave-one-out position errors and their predicted covariances, linearized (module docstring).

    Parameters
    ----------
    problem : CalibrationProblem
    x : array_like, shape ``(n_x,)``
    unc : Uncertainty
        :func:`optcal.problem.uncertainty.parameter_uncertainty` of ``problem`` at ``x``.

    Returns
    -------
    errors : ndarray, shape ``(K, 3)``
        Model minus measured position of each pose as if left out (robot length unit); ``K`` the
        poses, at most :data:`LOO_POSES` of them (evenly spaced).
    covariances : ndarray, shape ``(K, 3, 3)``
        Their covariance under the noise model (no model error).
    """
    problem, _ = _sampled(problem)
    rows, m = problem.rows_per_pose, problem.n_poses
    c = np.asarray(problem.column_scales, dtype=float)
    W = whitening(problem.measurements, rows, problem.measure, problem.rotation_scale)
    Winv = np.linalg.inv(W)
    T, h = unc.basis, unc.inverse_hessian
    D = unc.row_covariance
    errors, covs = np.zeros((m, 3)), np.zeros((m, 3, 3))
    eye = np.eye(rows)
    for a, b, r, J in problem.data_blocks(x):
        Z = ((J * c[None, :]) @ T).reshape(b - a, rows, -1)  # whitened rows on the determined directions
        H = np.einsum("pik,k,pjk->pij", Z, h, Z)
        JcJ = np.einsum("pik,kl,pjl->pij", Z, unc.basis_mse, Z)
        A = np.linalg.inv(eye[None] - H)
        HD = H @ D
        mid = D[None] - HD - HD.transpose(0, 2, 1) + JcJ
        e = np.einsum("pij,pj->pi", A, r.reshape(b - a, rows))
        C = A @ mid @ A.transpose(0, 2, 1)
        Wi = Winv[a:b]
        errors[a:b] = np.einsum("pij,pj->pi", Wi, e)[:, :3]
        covs[a:b] = (Wi @ C @ Wi.transpose(0, 2, 1))[:, :3, :3]
    return errors, covs


def nees(errors, covariances) -> np.ndarray:
    """``e_i^T C_i^-1 e_i`` per row, ``(K, 3), (K, 3, 3) -> (K,)``."""
    sol = np.linalg.solve(covariances, errors[..., None])[..., 0]
    return np.einsum("ki,ki->k", errors, sol)


def estimate_model_error(errors, covariances, target: float = NEES_TARGET, shapes=None) -> float:
    """``tau >= 0`` with ``mean nees(errors, covariances + tau^2 M) = target`` (0 when the plain
    covariances already give at most ``target``); ``M`` is ``I`` or ``shapes`` ``(K, 3, 3)``, a
    model error of another form per row (e.g. growing with the distance from the calibration poses)."""
    errors = np.asarray(errors, dtype=float)
    if len(errors) == 0:
        return 0.0
    eye = np.eye(3)[None] if shapes is None else np.asarray(shapes, dtype=float)

    def excess(log_tau2):
        return float(np.mean(nees(errors, covariances + np.exp(log_tau2) * eye))) - target

    size = float(np.mean(np.trace(eye, axis1=1, axis2=2))) / 3.0
    if not size > 0:
        return 0.0
    scale2 = float(np.mean(np.sum(errors ** 2, axis=1))) / size
    if scale2 <= 0 or excess(np.log(scale2) - 60.0) <= 0:
        return 0.0
    return float(np.sqrt(np.exp(_decreasing_root(excess, np.log(scale2) - 60.0, np.log(scale2) + 5.0))))


def _decreasing_root(f, lo: float, hi: float, xtol: float = 1e-6) -> float:
    """The root of a decreasing ``f`` in ``[lo, hi]`` (``f(lo) > 0``) to ``xtol``, by bisection: the
    mean NEES falls monotonically as the model error grows, and bisection needs no scipy.optimize
    (0.3 s of import for a command's one scalar root). ``hi`` when ``f(hi) >= 0``."""
    if f(hi) >= 0:
        return hi
    while hi - lo > xtol:
        mid = 0.5 * (lo + hi)
        if f(mid) > 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def estimate_tail_dof(errors, covariances, model_error: float = 0.0) -> float:
    """``nu`` of the multivariate Student t (covariance ``covariances + model_error^2 I``) most
    likely for the leave-one-out ``errors`` (module docstring, "Tails"); ``inf`` for the Gaussian.

    The log-likelihoods of the t (for each ``nu`` of :data:`TAIL_DOF_GRID`) and of the Gaussian are
    closed forms in ``z = e^T C^-1 e`` (``math.lgamma``, no scipy.stats: an identification
    estimates ``nu`` with its model error and loads no scipy package).

    Parameters
    ----------
    errors : array_like, shape ``(K, 3)``
    covariances : array_like, shape ``(K, 3, 3)``
    model_error : float
        ``tau`` of :func:`estimate_model_error`.

    Returns
    -------
    float
        ``nu`` (``> 2``) or ``inf``.
    """
    errors = np.asarray(errors, dtype=float)
    if len(errors) < 2:
        return float("inf")
    z = nees(errors, np.asarray(covariances) + float(model_error) ** 2 * np.eye(3)[None])
    nu = TAIL_DOF_GRID
    norm = np.array([math.lgamma(0.5 * (v + 3.0)) - math.lgamma(0.5 * v) for v in nu])
    # density of e (3-d t of covariance C, scale C (nu - 2) / nu), the common -0.5 log|C| left out
    loglik = (len(z) * (norm - 1.5 * np.log(math.pi * (nu - 2.0)))
              - 0.5 * (nu + 3.0) * np.sum(np.log1p(z[None, :] / (nu[:, None] - 2.0)), axis=1))
    gauss = -1.5 * len(z) * math.log(2.0 * math.pi) - 0.5 * float(np.sum(z))
    k = int(np.argmax(loglik))
    return float("inf") if gauss >= loglik[k] or k == len(nu) - 1 else float(nu[k])


SCALE_NODES = 400
"""Equal-probability nodes of the estimated scale's distribution in :func:`ellipsoid_radius`."""


def ellipsoid_radius(nu: float, level: float = 0.95, scale_dof: float = math.inf) -> float:
    """``r`` with ``P(e^T C^-1 e <= r) = level`` for a 3-d error of covariance ``C`` that is the
    product of a Student t's pose-to-pose scale (``nu`` degrees of freedom; ``inf``: Gaussian) and
    a common scale estimated with ``scale_dof`` degrees of freedom (module docstring, "Estimated
    scale"; ``inf``: known). ``3 (nu - 2) / nu F_{3,nu}^-1(level)`` for a known scale
    (``chi2_3^-1(level)`` for ``nu = inf``), ``3 (d - 2) / d F_{3,d}^-1(level)`` for a Gaussian of
    estimated scale; both finite: by :data:`SCALE_NODES` equal-probability nodes of the scale."""
    if not np.isfinite(nu) and not np.isfinite(scale_dof) and level == 0.95:
        return CHI2_3_95
    import scipy.stats  # 0.3 s of import: only for a finite nu or scale_dof, or another level

    if not np.isfinite(scale_dof) or scale_dof <= 2:
        return _t_radius(nu, level, scipy.stats)
    d = float(scale_dof)
    if not np.isfinite(nu):
        return float(3.0 * (d - 2.0) / d * scipy.stats.f.ppf(level, 3, d))
    u = (d - 2.0) / scipy.stats.chi2.ppf((np.arange(SCALE_NODES) + 0.5) / SCALE_NODES, d)  # mean-1 scales

    def excess(log_r):  # P(z <= r) - level, z = u w chi2_3 with w the t's scale
        return level - float(np.mean(scipy.stats.f.cdf(np.exp(log_r) / u * nu / (3.0 * (nu - 2.0)), 3, nu)))

    lo = math.log(_t_radius(nu, level, scipy.stats))
    return float(math.exp(_decreasing_root(excess, lo, lo + 3.0, 1e-7)))


def _t_radius(nu, level, stats) -> float:
    if not np.isfinite(nu):
        return float(stats.chi2.ppf(level, 3))
    return float(3.0 * (nu - 2.0) / nu * stats.f.ppf(level, 3, nu))


def loo_outlier_test(errors, covariances, model_error: float = 0.0) -> tuple:
    """Data snooping on the leave-one-out errors: is any pose's error beyond the noise model?

    ``z_i = e_(i)^T (C_(i) + tau^2 I)^-1 e_(i)`` is chi-square with 3 degrees of freedom for a
    pose that fits the model; ``p_i = P(chi2_3 > z_i)`` and its Bonferroni adjustment
    ``min(1, K p_i)`` over the ``K`` poses (a pose is an outlier at level ``a`` when the adjusted
    ``p_i < a``: the family-wise error of testing every pose).

    Parameters
    ----------
    errors : array_like, shape ``(K, 3)``
    covariances : array_like, shape ``(K, 3, 3)``
        :func:`loo_position_errors`.
    model_error : float
        ``tau`` (:func:`estimate_model_error`).

    Returns
    -------
    z, p, adjusted : ndarray, shape ``(K,)``
    """
    from .row_noise import chi2_3_sf

    C = np.asarray(covariances, dtype=float) + float(model_error) ** 2 * np.eye(3)[None]
    z = nees(np.asarray(errors, dtype=float), C)
    p = np.array([chi2_3_sf(v) for v in z])
    return z, p, np.minimum(1.0, len(z) * p)
