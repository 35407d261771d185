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
:data:`~optcal.problem.variance_components.RTOL`
(:func:`~optcal.problem.variance_components.iterate_weights`, the loop of one file). A stated
``--sigma-position`` or ``--sigma-rotation`` is held and the other estimated; with both stated
nothing is.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..blockqr import BlockQR
from ..measures.fit import fit_campaign
from ..problem.variance_components import iterate_weights

RANK_RTOL = 1e-10
"""Singular values of the whitened Jacobian below this fraction of the largest are gauges."""


def _row_groups(problem) -> tuple[np.ndarray, np.ndarray]:
    """``(rotation, seen)`` flags of every stacked data row ``(n_data,)``: a pose block's rows 3-5
    are rotation rows; a row with weight 0 (a missing component) is not seen."""
    rot, seen = [], []
    for b in problem.campaign.blocks:
        rows = b.weights.shape[1]
        mask = np.zeros(rows, dtype=bool)
        if b.type.has_rotation:
            mask[3:] = True
        rot.append(np.tile(mask, len(b.weights)))
        seen.append(b.weights.reshape(-1) > 0)
    return np.concatenate(rot), np.concatenate(seen)


def group_variances(problem, x, sigma: float = 1.0) -> tuple[float, float, float, float]:
    """``(s_p^2, s_r^2, R_p, R_r)`` of the data rows of a campaign problem at ``x`` (module
    docstring), as :func:`optcal.problem.variance_components.group_variances` gives them: the
    position rows in the length unit (the blocks' whitening by the stated ``sigma`` undone), the
    rotation rows times the rotation weight."""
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
    v2 *= sigma ** 2
    return v2[0] / max(red[0], 1e-300), v2[1] / max(red[1], 1e-300), float(red[0]), float(red[1])


def _reweighted(campaign, factor: float):
    """The campaign with every pose block's rotation rows weighted ``factor`` times as much."""
    blocks = []
    for b in campaign.blocks:
        if b.type.has_rotation:
            w = b.weights.copy()
            w[:, 3:] *= factor
            b = dataclasses.replace(b, weights=w)
        blocks.append(b)
    return dataclasses.replace(campaign, blocks=blocks)


def fit_sessions(build, campaign, noise, L: float, solver: str, options: dict):
    """Fit the sessions ``campaign`` with the rotation weight estimated (module docstring).

    Parameters
    ----------
    build : callable
        ``build(campaign) -> CampaignProblem``.
    campaign : Campaign
        Its pose blocks as :func:`optcal.measures.position.block_from_measurements` weights them
        for ``noise``: position rows ``1/sigma`` (``noise.position``, else 1), rotation rows
        ``1/noise.rotation``, else ``L/sigma``.
    noise : NoiseModel
        The stated sigmas (a stated one is held; both stated: nothing is estimated).
    L : float
        The robot's characteristic length.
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
    if noise.rotation_scale is not None or not any(b.type.has_rotation for b in campaign.blocks):
        return problem, result, None
    sigma = 1.0 if noise.position is None else noise.position
    ell = L if noise.rotation is None else sigma / noise.rotation
    state = {"campaign": campaign, "ell": ell}

    def rebuild(_, new):
        state["campaign"] = _reweighted(state["campaign"], new / state["ell"])
        state["ell"] = new
        return build(state["campaign"])

    def solve(p, x0):
        return fit_campaign(p, solver, {**options, **({} if x0 is None else {"x0": x0})})

    result, problem, components = iterate_weights(problem, result, noise, ell,
                                                  lambda p, x: group_variances(p, x, sigma), rebuild, solve)
    return problem, result, components
