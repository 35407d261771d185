"""Choosing a campaign fit's model from its training data: significance and workspace risk.

A fit of a campaign study may name a ``candidate`` model (``{params: "all,scale", alpha: 0.01}``:
the study's parameters plus joint terms). Both are fitted to the training campaign; the candidate
is kept when both tests below keep it. Nothing of the test campaigns enters the choice.

1. **Significance** (the nested-model F test). With the whitened residual sums of squares
   ``RSS_0`` (``p_0`` fitted unknowns) and ``RSS_1`` (``p_1``), ``n`` residual rows,

       ``F = ((RSS_0 - RSS_1) / (p_1 - p_0)) / (RSS_1 / (n - p_1))``

   is, when the smaller model is right and the noise Gaussian, F-distributed with
   ``(p_1 - p_0, n - p_1)`` degrees of freedom; the test keeps the candidate when
   ``P(F' >= F) < alpha``: the extra terms explain more of the training residual than noise would.
   It says nothing about how well the extra terms are determined: a term nearly collinear with
   others on the training poses (a joint's scale where that joint barely moves: ``scale x q``
   then looks like an offset) can be significant and still extrapolate badly.
2. **Workspace risk** (Mallows' Cp, C. L. Mallows, "Some comments on C_p", Technometrics 15,
   1973, evaluated on the robot's workspace instead of the training poses; the bias-variance
   split of the expected prediction error, Hastie, Tibshirani & Friedman, *The Elements of
   Statistical Learning*, 2nd ed., 2009, sec. 7.3). At ``K`` joint configurations uniform within
   the joint limits (:data:`POSES`, 10 % margin) both fits predict the tool point, ``f_0`` and
   ``f_1``, with the covariance traces ``V_0``, ``V_1`` of their robot errors (linearized; both
   on the candidate's noise level ``RSS_1 / (n - p_1)``, as Cp takes it from the larger model).
   If the candidate is unbiased, ``E|f_1 - f_0|^2 = b_0^2 + V_1 - V_0`` estimates the smaller
   model's squared bias ``b_0^2``, so its mean squared error is ``b_0^2 + V_0`` against the
   candidate's ``V_1``: the candidate is kept when

       ``2 (mean V_1 - mean V_0) < mean |f_1 - f_0|^2``,

   i.e. when the change it makes to the predictions over the workspace exceeds twice the
   prediction variance it adds (at the training poses, with ``sigma`` known, this is Cp).
"""
from __future__ import annotations

import numpy as np
import scipy.stats

from ..kinematics import kinematics_for
from ..kinematics.sampling import uniform_poses
from ..measures.fit import fit_campaign
from ..measures.prior import campaign_problem

ALPHA = 0.01
"""Default significance level of the candidate's extra terms."""

POSES = 200
"""Joint configurations (uniform within the limits, 10 % margin) of the workspace risk."""


def nested_f_test(small, big) -> dict:
    """``{"F", "p", "df": [d1, d2]}`` of two fits ``(problem, result)`` of the same rows, ``big``
    with more unknowns (its residual sum of squares at most ``small``'s up to round-off)."""
    (p0, r0), (p1, r1) = small, big
    rss0, rss1 = 2.0 * r0.cost, 2.0 * r1.cost
    d1, d2 = p1.n_x - p0.n_x, p1.n_data - p1.n_x
    if d1 <= 0 or d2 <= 0 or rss1 <= 0:
        return {"F": None, "p": None, "df": [int(d1), int(d2)]}
    F = max(rss0 - rss1, 0.0) / d1 / (rss1 / d2)
    return {"F": float(F), "p": float(scipy.stats.f.sf(F, d1, d2)), "df": [int(d1), int(d2)]}


def tool_predictions(problem, result, Q) -> tuple:
    """Tool points ``(K, 3)`` of a campaign fit at joints ``Q`` ``(K, N)`` and the trace ``(K,)``
    of their covariance from the fit's robot errors (its :attr:`uncertainty`, linearized; None
    when the fit has none), length unit."""
    layout = problem.layout
    kin = kinematics_for(layout)
    p = layout.expand(result.z[: layout.n])
    P = kin.positions(Q, p)
    if result.uncertainty is None:
        return P, None
    own = np.flatnonzero(problem.kept < layout.n)  # the robot's variables (the nuisance moves no tool)
    Jp = kin.position_jacobian(Q, p)[:, :, [int(layout.columns[problem.kept[i]]) for i in own]]
    cov = result.uncertainty.cov[np.ix_(own, own)]
    return P, np.einsum("kia,ab,kib->k", Jp, cov, Jp)


def workspace_risk(small, big, Q) -> dict:
    """The workspace-risk test of two fits ``(problem, result)`` at joints ``Q`` (module
    docstring): ``{"change", "sd_small", "sd_big"}`` (root mean squares over ``Q``, length unit)
    and ``"kept"``; ``kept`` False when a fit has no covariance."""
    (p0, r0), (p1, r1) = small, big
    P0, V0 = tool_predictions(p0, r0, Q)
    P1, V1 = tool_predictions(p1, r1, Q)
    change = float(np.mean(np.sum((P1 - P0) ** 2, axis=1)))
    if V0 is None or V1 is None:
        return {"change": float(np.sqrt(change)), "sd_small": None, "sd_big": None, "kept": False}
    s2 = lambda p, r: 2.0 * r.cost / max(p.n_data - p.n_x, 1)  # noqa: E731  (whitened variance factor)
    v0 = float(np.mean(V0)) * s2(p1, r1) / s2(p0, r0)
    v1 = float(np.mean(V1))
    return {"change": float(np.sqrt(change)), "sd_small": float(np.sqrt(v0)), "sd_big": float(np.sqrt(v1)),
            "kept": bool(2.0 * (v1 - v0) < change)}


def choose_model(problem, result, candidate_layout, campaign, prior, alpha: float, iterations: int) -> tuple:
    """``(problem, result, test)``: the fit of ``candidate_layout`` to ``campaign`` (read for its
    robot) when both the F test at level ``alpha`` and the workspace risk keep it (module
    docstring), else the given ``problem, result``; ``test`` = :func:`nested_f_test` with
    ``"alpha"``, ``"f_kept"``, ``"workspace"`` (:func:`workspace_risk`) and ``"kept"``."""
    alt = campaign_problem(candidate_layout, campaign, prior)
    alt_res = fit_campaign(alt, options={"max_iter": iterations})
    test = nested_f_test((problem, result), (alt, alt_res))
    f_kept = test["p"] is not None and alt_res.converged and test["p"] < alpha
    Q = uniform_poses(problem.layout.robot, POSES, seed=0, margin=0.1)
    risk = workspace_risk((problem, result), (alt, alt_res), Q)
    kept = f_kept and risk["kept"]
    test.update(alpha=float(alpha), f_kept=bool(f_kept), workspace=risk, kept=bool(kept))
    return (alt, alt_res, test) if kept else (problem, result, test)
