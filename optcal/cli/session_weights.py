"""Rotation weighting of ``identify A.csv B.csv ... --sessions --measure pose``: the default of a
single file (:data:`optcal.solvers.policy.ROTATION_WEIGHTING`, issue 22 item 7), so one pose data
set gets the same weighting as one file or as several sessions.

The rotation rows start weighted by the robot's characteristic length ``L`` (a campaign pose
block's default) and are re-weighted by the ratio of the position and rotation noise that
variance-component estimation finds in the fit's own residuals, as
:func:`optcal.problem.variance_components.solve_weighted` does for one file: at the solution, with
``A`` the whitened, column-scaled data Jacobian, the hat matrix' diagonal ``h_i`` (on the range of
``A``: the campaign's gauges are not determined) gives the redundancy numbers ``1 - h_i``, summed
over the position rows and the rotation rows of every session (``R_p``, ``R_r``), and
``s_g^2 = ||v_g||^2 / R_g``. The rotation weight becomes ``ell = s_p / (s_r / ell)`` and the
sessions are fitted again from the previous solution until ``ell`` changes by less than
:data:`~optcal.problem.variance_components.RTOL`. A stated ``--sigma-rotation`` (with or without
``--sigma-position``) is held: nothing is estimated.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..blockqr import BlockQR
from ..measures.fit import fit_campaign
from ..problem.variance_components import MAX_ROUNDS, MIN_REDUNDANCY, RTOL, VarianceComponents

RANK_RTOL = 1e-10
"""Singular values of the whitened Jacobian below this fraction of the largest are gauges."""


def _row_groups(problem) -> tuple[np.ndarray, np.ndarray]:
    """``(rotation, seen)`` flags of every stacked data row ``(n_data,)``: a pose block's rows 3-5
    are rotation rows; a row with weight 0 (a missing component) is not seen."""
    rot, seen = [], []
    for b in problem.campaign.blocks:
        rows = b.weights.shape[1]
        mask = np.zeros(rows, dtype=bool)
        if b.type.name == "pose":
            mask[3:] = True
        rot.append(np.tile(mask, len(b.weights)))
        seen.append(b.weights.reshape(-1) > 0)
    return np.concatenate(rot), np.concatenate(seen)


def group_variances(problem, x) -> tuple[float, float, float, float]:
    """``(s_p^2, s_r^2, R_p, R_r)`` of the whitened data rows of a campaign problem at ``x``
    (module docstring)."""
    c = np.asarray(problem.column_scales, dtype=float)
    chunks = [(lo, hi, r, J * c[None, :]) for lo, hi, r, J in problem.data_blocks(x)]
    acc = BlockQR(problem.n_x)
    for _, _, _, Js in chunks:
        acc.add(Js)
    _, s, Vt = np.linalg.svd(acc.R)
    k = int(np.sum(s > RANK_RTOL * s[0])) if s.size and s[0] > 0 else 0
    M = Vt[:k].T / s[:k]
    rot, seen = _row_groups(problem)
    red, v2 = np.zeros(2), np.zeros(2)
    for lo, hi, r, Js in chunks:
        h = np.sum((Js @ M) ** 2, axis=1)
        g, ok = rot[lo:hi], seen[lo:hi]
        for i, rows in enumerate((~g & ok, g & ok)):
            red[i] += float(np.sum(1.0 - h[rows]))
            v2[i] += float(np.sum(r[rows] ** 2))
    return v2[0] / max(red[0], 1e-300), v2[1] / max(red[1], 1e-300), float(red[0]), float(red[1])


def _reweighted(campaign, factor: float):
    """The campaign with every pose block's rotation rows weighted ``factor`` times as much."""
    blocks = []
    for b in campaign.blocks:
        if b.type.name == "pose":
            w = b.weights.copy()
            w[:, 3:] *= factor
            b = dataclasses.replace(b, weights=w)
        blocks.append(b)
    return dataclasses.replace(campaign, blocks=blocks)


def fit_sessions(build, campaign, noise, ell: float, solver: str, options: dict):
    """Fit the sessions ``campaign`` with the rotation weight estimated (module docstring).

    Parameters
    ----------
    build : callable
        ``build(campaign) -> CampaignProblem``.
    campaign : Campaign
        Its pose blocks' rotation rows weighted ``ell`` (length per radian) relative to the
        position rows.
    noise : NoiseModel
        The stated sigmas (``rotation`` stated: nothing is estimated).
    ell : float
    solver : str
    options : dict
        Solver options (``max_iter``).

    Returns
    -------
    problem : CampaignProblem
        The final (re-weighted) problem.
    result : CampaignResult
    components : VarianceComponents or None
        The noise behind the weighting (None when nothing was estimated).
    """
    problem = build(campaign)
    result = fit_campaign(problem, solver, options)
    if noise.rotation is not None or not any(b.type.name == "pose" for b in campaign.blocks):
        return problem, result, None
    s_p2, s_r2, R_p, R_r = group_variances(problem, result.x)
    rounds, converged, iterations = 1, False, result.iterations
    while rounds < MAX_ROUNDS and result.converged and min(R_p, R_r) >= MIN_REDUNDANCY:
        sp = math.sqrt(s_p2) if noise.position is None else 1.0  # stated: the whitened rows' unit
        sr = math.sqrt(s_r2) / ell
        if not (sp > 0 and sr > 0 and math.isfinite(sp / sr)):
            break
        new = sp / sr
        if abs(new - ell) <= RTOL * ell:
            converged = True
            break
        campaign, ell = _reweighted(campaign, new / ell), new
        problem = build(campaign)
        start = {"x0": result.x} if result.x.shape == (problem.n_x,) else {}  # the same unknowns: warm start
        result = fit_campaign(problem, solver, {**options, **start})
        rounds += 1
        iterations += result.iterations
        s_p2, s_r2, R_p, R_r = group_variances(problem, result.x)
    sigma = 1.0 if noise.position is None else noise.position  # the position rows' stated sigma
    sp = math.sqrt(s_p2) * sigma if noise.position is None else noise.position
    return problem, result, VarianceComponents(sp, math.sqrt(s_r2) / ell * sigma, ell, "estimated", rounds,
                                               converged, {"position": R_p, "rotation": R_r}, iterations)
