"""Covariance of a campaign calibration and the predicted tool point, on what the data determine.

The campaign problem offers the solvers' interface (``data_blocks``, ``column_scales``,
``n_x``); the covariance is the one :mod:`optcal.problem.uncertainty` computes for a calibration
problem, with the same parts (:func:`~optcal.problem.uncertainty.determined_directions`,
:func:`~optcal.problem.uncertainty.sandwich`) and one noise group per campaign **block** (a
block's rows share a measurement type and a stated sigma). At the solution ``x`` ``(n_x,)``
(gauges excluded: they are not variables of the reduced formulation, and named in
:attr:`Uncertainty.not_determined`), with ``J`` the whitened Jacobian (rows weighted by
``1/sigma_b``) in column-scaled coordinates and ``T`` its determined directions:

* redundancy numbers ``r_i = 1 - h_ii``, ``h_ii = ||(J T diag(s^-1))_i||^2`` (the hat matrix'
  diagonal), summed over block ``b``'s seen rows to ``R_b = n_seen_b - tr(diag(s^-2) T^T J_b^T
  J_b T)`` (a missing reading's row is zero; ``sum_b R_b = n_rows - rank``);
* the variance component of block ``b``, ``s_b^2 = ||v_b||^2 / R_b`` (``v_b`` its whitened
  residual rows; Foerstner, as :mod:`optcal.problem.variance_components`): the block's
  a-posteriori noise is ``s_b sigma_b`` (reported per block in the length unit);
* ``Cov(x) = H^-1 (sum_b s_b^2 J_b^T J_b) H^-1`` on ``T`` (the sandwich; ``H = J^T J``, plus
  ``lam S^2`` with a prior, :mod:`optcal.measures.prior`: the spread of the MAP estimate under
  the noise, its bias towards the nominal not in it).

The tool point at joints ``Q`` is predicted by
:func:`optcal.problem.uncertainty.predicted_position_covariance` with the robot's part of
``Cov(x)`` (the nuisance does not move the tool) and the pooled noise of the blocks that measure
the tool point (pivot, position). :func:`pivot_loo_errors` gives the pivot rows' leave-one-out
errors for the model-error estimate of :mod:`optcal.problem.model_error`.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from .. import linalg
from ..blockqr import BlockQR
from ..linalg import lapack
from ..problem.uncertainty import (PositionPredictor, Uncertainty, describe_direction,
                                   determined_directions)

POINT_TYPES = ("pivot", "position")
"""Block types whose rows measure the tool point (their noise is the prediction's noise)."""

GRAM_CONDITION = 1e4
"""Largest condition number of the determined part for which the covariance is taken from the
normal equations the solver formed (:func:`_determined`); above it, from a QR of the rows."""
MIN_REDUNDANCY = 0.5
"""A block with less redundancy than this keeps its stated sigma (``s_b = 1``): its residual
tells nothing of its noise (a single known distance among unknown points: R_b ~ 0.002)."""


def _block_label(block) -> str:
    return f"block {block.index + 1} {block.type.name}"


def _stated_sigma(block) -> float:
    w = np.asarray(block.weights, dtype=float)
    w = w[w > 0]
    return float(1.0 / np.median(w)) if w.size else math.nan


def campaign_uncertainty(problem, x) -> Uncertainty:
    """The covariance of the campaign solution ``x`` (module docstring).

    Parameters
    ----------
    problem : CampaignProblem
    x : array_like, shape ``(n_x,)``

    Returns
    -------
    Uncertainty
        ``sigma`` and ``redundancy`` per block (``'block 1 pivot'``: a-posteriori noise, length
        unit), ``position_noise`` the pooled noise of the tool-point blocks, ``names`` the
        variables (robot errors and nuisance).
    """
    x = np.asarray(x, dtype=float)
    c = np.asarray(problem.column_scales, dtype=float)
    blocks = problem.campaign.blocks
    T, inv, s, rest, M, vv = _determined(problem, x, c)
    k = T.shape[1]
    seen = np.array([np.count_nonzero(b.weights > 0) for b in blocks], dtype=float)
    red = seen - np.array([float(Mb.diagonal() @ inv) for Mb in M])  # sum_i h_ii = tr(J_b H^-1 J_b^T)
    s2 = np.where(red > MIN_REDUNDANCY, vv / np.maximum(red, MIN_REDUNDANCY), 1.0)
    cov_z = inv[:, None] * sum(v * Mb for v, Mb in zip(s2, M)) * inv[None, :] if M else np.zeros((k, k))
    cov = c[:, None] * (T @ cov_z @ T.T) * c[None, :]
    names = problem.variable_names
    factors = _file_factors(problem)
    sigma = {_block_label(b): math.sqrt(v) * _stated_sigma(b) for b, v in zip(blocks, s2)}
    redundancy = {_block_label(b): float(R) for b, R in zip(blocks, red)}
    point = [(sigma[_block_label(b)], red[i]) for i, b in enumerate(blocks) if b.type.name in POINT_TYPES]
    w = sum(R for _, R in point)
    noise2 = sum(sg ** 2 * R for sg, R in point) / w if w > 0 else 0.0
    loose = list(problem.gauges.words) + [describe_direction(c * v, names, factors) for v in rest.T]
    return Uncertainty(method="least squares on the campaign's identifiable entries: sandwich "
                              "H^-1 (sum_b s_b^2 J_b^T J_b) H^-1, s_b^2 per block",
                       names=tuple(names), cov=cov, rank=k,
                       condition_number=float(s[0] / s[k - 1]) if k else math.inf, sigma=sigma,
                       redundancy=redundancy, source="estimated", not_determined=tuple(loose),
                       position_noise=noise2 * np.eye(3), basis=T, inverse_hessian=inv,
                       basis_covariance=cov_z)


def _determined(problem, x, c) -> tuple:
    """:func:`~optcal.problem.uncertainty.determined_directions` ``T, inv, s, rest`` of the
    column-scaled whitened rows at ``x``, with ``M_b = (J_b T)^T (J_b T)`` ``(k, k)`` and
    ``||r_b||^2`` ``(n_blocks,)`` per block.

    A small campaign's remembered evaluation gives them without a pass over the rows
    (:class:`~optcal.measures.evaluate.StackedRows`: the ``J^T J`` and each block's ``J_b^T J_b``
    the solver's last iteration formed, ``T`` and ``s`` from the eigenvectors and eigenvalues of
    the column-scaled ``J^T J``) when the solver could factor that Gram (no prior, no constraints,
    ``J^T J`` well conditioned, :func:`optcal.problem.reduction.normal_reduction`) and the determined part has a
    condition number of at most :data:`GRAM_CONDITION` (the Gram's round-off, ``~cond^2 eps``,
    stays below 1e-8); otherwise the rows are factored by blockwise QR, block by block (the
    accuracy of ``J`` itself).
    """
    n = problem.n_x
    cap = problem.gauges.rank if problem.kind == "full" else n
    stack = getattr(problem, "_stack", None)
    if stack is not None and problem.lam == 0 and not problem.has_constraints:
        z = problem.full(x)
        if stack.reduction(z) is not None:  # the solver's test: J^T J well conditioned
            lam, V, info = lapack.dsyevd(c[:, None] * stack.normal_equations(z)[0] * c[None, :], lower=1)
            s, V = np.sqrt(np.maximum(lam[::-1], 0.0)), V[:, ::-1]  # singular values, descending
            k = min(int(np.count_nonzero(s > problem.rtol * s[0])), cap)
            if info == 0 and k and s[0] <= GRAM_CONDITION * s[k - 1]:
                T, r = V[:, :k], stack(z, jacobian=False)[0]
                Tx = c[:, None] * T  # J_b T = (J_b / c) (c T): the Grams are in x
                M = [Tx[v].T @ G @ Tx[v] for v, G in stack.block_grams(z)]
                return (T, 1.0 / s[:k] ** 2, s, V[:, k:], M,
                        np.array([float(r[lo:hi] @ r[lo:hi]) for lo, hi in stack.spans]))
    blocks = problem.campaign.blocks
    total, parts, vv = BlockQR(n), [BlockQR(n) for _ in blocks], np.zeros(len(blocks))
    for lo, _, r, J in problem.data_blocks(x):
        b = problem.block_of_rows(lo)
        parts[b].add(J * c[None, :])
        vv[b] += float(r @ r)
    for p in parts:  # [J_1; J_2; ...] and [R_1; R_2; ...] have the same R^T R
        total.add(p.R)
    if problem.lam > 0:  # prior rows (optcal.measures.prior): in H, not in the noise (the regularized sandwich)
        total.add(np.diag(math.sqrt(problem.lam) * np.asarray(problem.regularization_scaling) * c))
    B = linalg.null_space(problem.constraint_matrix * c[None, :]) if problem.has_constraints else np.eye(n)
    B = B if np.all(np.isfinite(total.R)) else B[:, :0]  # a non-finite Jacobian: nothing determined
    T, inv, s, rest = determined_directions(total.R @ B, B, problem.rtol, cap)
    return T, inv, s, rest, [(p.R @ T).T @ (p.R @ T) for p in parts], vv


def _file_factors(problem) -> np.ndarray:
    """File units per internal unit of the variables ``(n_x,)``, those of their values
    (:class:`~optcal.model.parameter_blocks.ParameterBlocks`: the robot's angles, a further
    session's frame angles and a joint side's offsets in the file's angle unit; lengths, tilts 1)."""
    return problem.variable_layout.file_factors()


def campaign_std(problem, unc: Uncertainty) -> dict:
    """``{variable name: standard deviation}`` in the unit of the value: robot errors and the
    sessions' frames in the robot file's units, the other nuisance in the length unit (tilts
    dimensionless); the gauges are not variables."""
    std = np.sqrt(np.clip(np.diag(unc.cov), 0.0, None)) * _file_factors(problem)
    return {n: float(v) for n, v in zip(unc.names, std)}


def campaign_predictor(problem, x, unc: Uncertainty, backend: str = "numpy") -> tuple:
    """``(PositionPredictor, Uncertainty)`` of the tool point: the calibrated robot at ``x`` and
    the covariance of its variable robot errors (the nuisance left out), for
    :func:`optcal.problem.uncertainty.predicted_position_covariance`."""
    layout = problem.layout
    robot_vars = np.flatnonzero(problem.kept < layout.n)
    columns = tuple(int(layout.columns[problem.kept[i]]) for i in robot_vars)
    kinematic = layout.expand(problem.to_full(x))
    sub = dataclasses.replace(unc, names=tuple(unc.names[i] for i in robot_vars),
                              cov=unc.cov[np.ix_(robot_vars, robot_vars)])
    return PositionPredictor(layout, columns, kinematic, backend), sub


def pivot_loo_errors(problem, x, unc: Uncertainty) -> tuple:
    """Leave-one-out errors of the pivot rows and their covariances, linearized (the blockwise
    hat-matrix identity of :mod:`optcal.problem.model_error`, one observation = 3 rows).

    Returns
    -------
    errors : ndarray, shape ``(K, 3)``
        Tool point minus fitted centre of each fully seen pivot row, as if left out (length unit).
    covariances : ndarray, shape ``(K, 3, 3)``
        Their covariance under the blocks' noise (no model error).
    """
    c = np.asarray(problem.column_scales, dtype=float)
    T, h = unc.basis, unc.inverse_hessian
    blocks = problem.campaign.blocks
    errs, covs = [], []
    for lo, hi, r, J in problem.data_blocks(x):
        b = problem.block_of_rows(lo)
        blk = blocks[b]
        if blk.type.name != "pivot":
            continue
        a0 = problem.block_row_start(b)
        w = blk.weights.reshape(-1)[lo - a0: hi - a0].reshape(-1, 3)
        ok = np.all(w > 0, axis=1)
        Z = ((J * c[None, :]) @ T).reshape(-1, 3, T.shape[1])[ok]
        s_b = unc.sigma[_block_label(blk)] / _stated_sigma(blk)  # whitened noise of the block's rows
        D = s_b ** 2 * np.eye(3)
        H = np.einsum("pik,k,pjk->pij", Z, h, Z)
        JcJ = np.einsum("pik,kl,pjl->pij", Z, unc.basis_covariance, Z)
        A = np.linalg.inv(np.eye(3)[None] - H)
        HD = H @ D
        e = np.einsum("pij,pj->pi", A, r.reshape(-1, 3)[ok]) / w[ok]
        C = A @ (D[None] - HD - HD.transpose(0, 2, 1) + JcJ) @ A.transpose(0, 2, 1)
        errs.append(e)
        covs.append(C / (w[ok][:, :, None] * w[ok][:, None, :]))
    if not errs:
        return np.zeros((0, 3)), np.zeros((0, 3, 3))
    return np.concatenate(errs), np.concatenate(covs)
