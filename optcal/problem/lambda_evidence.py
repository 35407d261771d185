"""Type-II maximum likelihood ("evidence") choice of the Tikhonov weight (issue 22 item 9).

The regularized fit ``1/2 ||r||^2 + 1/2 lam ||S x||^2`` is the MAP estimate of the Bayesian linear
model of the standard form (:mod:`optcal.problem.lambda_choice`, the problem linearized at its
start, the unregularized base/tool frames projected out)

.. code-block:: text

    b = A y + e,   e ~ N(0, sigma^2 I_m),   y = S x ~ N(0, tau^2 I),   lam = sigma^2 / tau^2

with ``m = n_data - n_free`` (the frames, a flat prior, are integrated out: the restricted
likelihood of the projected data). Integrating ``y`` out, ``b ~ N(0, sigma^2 (I + A A^T / lam))``;
with the SVD ``A = U diag(s) V^T``, ``beta = U^T b``, ``f_i = s_i^2 / (s_i^2 + lam)`` and
``sigma^2`` profiled out (its maximum-likelihood value, or integrated with the prior
``1 / sigma^2``: the same function), minus twice the log marginal likelihood is, up to a constant,

.. code-block:: text

    F(lam) = m log( sum_i (1 - f_i) beta_i^2 + ||b_perp||^2 ) - sum_i log(1 - f_i)

the generalized maximum likelihood (GML) criterion of Wahba (1985, "A comparison of GCV and GML
for choosing the smoothing parameter in the generalized spline smoothing problem", Ann. Statist.
13, 1378-1402) and the evidence of MacKay (1992, "Bayesian interpolation", Neural Computation 4,
415-447). ``lam`` maximizes the marginal likelihood (minimizes ``F``). Unlike GCV, a prediction
criterion whose minimum is flat and variable on small samples, the likelihood has a sharper
optimum and a smaller sampling variance (Wahba 1985; Kohn, Ansley & Tharm 1991, JASA 86,
1042-1050; Reiss & Ogden 2009, JRSS B 71, 505-523) and is less prone to GCV's occasional far too
small lambda (undersmoothing), the failure seen on tens of poses (docs/solvers.md).

The model is a linear mixed model: the frames are its fixed effects, the scaled joint errors its
random effects of variance ``tau^2``, and ``-F / 2`` is its profile restricted (REML) log-likelihood
(Patterson & Thompson 1971, Biometrika 58, 545-554). The limit ``lam -> infinity`` (``tau = 0``) is
the frames-only model (no joint errors), ``F(inf) = m log ||b||^2``. **Frames only is the null
hypothesis**, as in the cross-validated rule: the joint errors are added only when the restricted
likelihood ratio test of ``tau^2 = 0``, ``RLRT = F(inf) - F(lam) >= 0``, rejects it at the 5 %
level. ``tau^2 = 0`` is on the boundary of the parameter space, so the statistic's null
distribution is the 50:50 mixture of chi^2_0 and chi^2_1 (Self & Liang 1987, JASA 82, 605-610;
Stram & Lee 1994, Biometrics 50, 1171-1177), whose 5 % critical value is the 10 % point of
chi^2_1, 2.71 (:data:`RLRT_CRITICAL`); in finite samples the point mass at 0 is larger than 1/2
(Crainiceanu & Ruppert 2004, JRSS B 66, 165-185), so the test errs towards frames only.
"""
from __future__ import annotations

from statistics import NormalDist

import numpy as np

from .lambda_choice import standard_form

SPAN = (-14.0, 8.0)
"""Decades of the search path relative to ``s_max^2``: from a prior far looser than any column to
one 1e8 times tighter (filter factors below 1e-8: frames only in effect)."""
RLRT_LEVEL = 0.05
"""Level of the test of ``tau^2 = 0`` (frames only): the conventional 5 %, as the cv rule's."""
RLRT_CRITICAL = NormalDist().inv_cdf(1.0 - RLRT_LEVEL) ** 2
"""5 % critical value of the 50:50 chi^2_0 : chi^2_1 mixture (2.706): the chi^2_1 quantile at
``1 - 2 level``, which is the square of the normal quantile at ``1 - level`` (no scipy.stats at import)."""
EVIDENCE_RULE = ("the lambda of maximum marginal (restricted) likelihood of the linearized model, noise variance "
                 "profiled out; frames only unless the likelihood ratio test of no joint errors rejects at 5 %")
"""The rule of :func:`evidence_lambda`, as reported (JSON ``lambda_evidence.rule``)."""


def neg_log_evidence(s2, beta, perp2, m, lam) -> np.ndarray:
    """``F(lam)`` of the module docstring for the weights ``lam`` ``(K,)``.

    Parameters
    ----------
    s2 : array_like, shape ``(r,)``
        Squared singular values of ``A``.
    beta : array_like, shape ``(r,)``
        ``U^T b``.
    perp2 : float
        ``||b||^2 - ||beta||^2`` (the part of ``b`` outside the range of ``A``).
    m : int
        Degrees of freedom of the (projected) data.
    lam : array_like, shape ``(K,)``
        Positive weights; ``inf`` gives ``F(inf)``.

    Returns
    -------
    ndarray, shape ``(K,)``
    """
    s2, beta = np.asarray(s2, dtype=float), np.asarray(beta, dtype=float)
    lam = np.atleast_1d(np.asarray(lam, dtype=float))[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        keep = np.where(np.isinf(lam), 1.0, lam / (lam + s2[None, :]))  # 1 - f_i
        logdet = np.sum(np.where(np.isinf(lam), 0.0, np.log1p(s2[None, :] / lam)), axis=1)
    quad = np.sum(keep * beta[None, :] ** 2, axis=1) + perp2
    return m * np.log(np.maximum(quad, 1e-300)) + logdet


def evidence_lambda(s2, beta, perp2, m, n_points: int = 221) -> dict:
    """The weight of maximum marginal likelihood (module docstring).

    Parameters
    ----------
    s2, beta, perp2, m
        As :func:`neg_log_evidence`.
    n_points : int
        Log-spaced weights of the search path (:data:`SPAN` decades times ``s_max^2``); the best is
        refined by a bounded scalar search in ``log lam``.

    Returns
    -------
    dict
        ``lam`` (``inf``: frames only), ``frames_only`` (bool), ``ml_lambda`` (the likelihood's
        maximum, ``inf`` when no finite weight beats frames only), ``rlrt`` (``F(inf) -
        F(ml_lambda)``, >= 0) and ``critical`` (:data:`RLRT_CRITICAL`), ``sigma2`` (noise
        variance of one row at ``lam``), ``tau`` (prior standard deviation of a scaled error,
        ``sqrt(sigma2 / lam)``; 0 for frames only), ``effective_parameters`` (``sum f_i``) and
        ``edge`` (``'lower'`` when the maximum is at the path's bottom, ``1e-14 s_max^2``, else None;
        the top is frames only).
    """
    from scipy.optimize import minimize_scalar

    s2, beta = np.asarray(s2, dtype=float), np.asarray(beta, dtype=float)
    smax2 = float(s2.max()) if s2.size and s2.max() > 0 else 1.0
    t = np.log(smax2) + np.log(10.0) * np.linspace(*SPAN, n_points)

    def F(v):
        return neg_log_evidence(s2, beta, perp2, m, np.exp(v))

    values, f_inf = F(t), float(neg_log_evidence(s2, beta, perp2, m, [np.inf])[0])
    k = int(np.argmin(values))
    lam, best = float(np.exp(t[k])), float(values[k])
    lo, hi = t[max(k - 1, 0)], t[min(k + 1, n_points - 1)]
    opt = minimize_scalar(lambda v: float(F(v)[0]), bounds=(lo, hi), method="bounded", options={"xatol": 1e-6})
    if opt.fun < best:
        lam, best = float(np.exp(opt.x)), float(opt.fun)
    if not best < f_inf or k == n_points - 1:
        lam, best = float("inf"), f_inf
    rlrt = f_inf - best
    ml_lambda = lam
    if rlrt < RLRT_CRITICAL:
        lam = float("inf")
    edge = "lower" if k == 0 and not np.isinf(lam) else None  # the path's bottom is at round-off: lam = 0
    keep = 1.0 if np.isinf(lam) else lam / (lam + s2)
    sigma2 = (float(np.sum(keep * beta ** 2)) + perp2) / max(m, 1)
    return {"lam": lam, "frames_only": bool(np.isinf(lam)), "ml_lambda": ml_lambda, "rlrt": rlrt,
            "critical": RLRT_CRITICAL, "sigma2": sigma2,
            "tau": 0.0 if np.isinf(lam) else float(np.sqrt(sigma2 / lam)),
            "effective_parameters": float(np.sum(1.0 - keep)), "edge": edge}


def choose_lambda_evidence(problem, x=None) -> dict:
    """:func:`evidence_lambda` of ``problem`` (its weight ignored) linearized at ``x`` (default its
    start, the closed-form frames and nominal joints), in the standard form of
    :func:`optcal.problem.lambda_choice.standard_form`.

    Parameters
    ----------
    problem : CalibrationProblem
    x : array_like, shape ``(n_x,)``, optional

    Returns
    -------
    dict
        As :func:`evidence_lambda`.
    """
    A, b, n_free = standard_form(problem, x)
    U, s, _ = np.linalg.svd(A, full_matrices=False)
    beta = U.T @ b
    return evidence_lambda(s * s, beta, max(float(b @ b) - float(beta @ beta), 0.0), A.shape[0] - n_free)
