"""The noise of the data rows behind a covariance (:mod:`.uncertainty`), and its factors.

Row noise ``Sigma_v`` is block diagonal per group of rows (position rows, rotation rows) with the
variance-component estimate ``s_g^2 = ||v_g||^2 / R_g`` of
:func:`optcal.problem.variance_components.group_variances` (``R_g`` the groups' redundancy
numbers), or the stated sigma where the problem's :class:`~optcal.problem.noise.NoiseModel` has
one; rows whitened by file covariances share one a-posteriori variance factor.
"""
from __future__ import annotations

import math

import numpy as np

from ..blockqr import BlockQR
from ..measurement_types.registry import rotation_rows
from .variance_components import group_variances


def row_groups(problem) -> list:
    """``[(name, row mask within one pose)]`` of the data rows' noise groups."""
    rows = problem.rows_per_pose
    if problem.measurements.covariances is not None:
        return [("whitened", np.ones(rows, bool))]
    if rotation_rows(problem.measure):  # 3 position rows, then 3 rotation rows
        return [("position", np.arange(rows) < 3), ("rotation", np.arange(rows) >= 3)]
    return [("position", np.ones(rows, bool))]


def group_sigmas(problem, x, groups) -> tuple:
    """``(whitened sigma per group, reported sigma per group, redundancy per group, source)``."""
    noise, ell = problem.noise, problem.rotation_scale
    s_p2, s_r2, R_p, R_r = group_variances(problem, x)
    if groups[0][0] == "whitened":
        f = math.sqrt(max((s_p2 * R_p + (s_r2 or 0.0) * (R_r or 0.0)) / max(R_p + (R_r or 0.0), 1e-300), 0.0))
        return {"whitened": f}, {"whitened": f}, {"whitened": R_p + (R_r or 0.0)}, "covariances"
    sp = noise.position if noise.position is not None else math.sqrt(s_p2)
    white, shown, red = {"position": sp}, {"position": sp}, {"position": R_p}
    stated = noise.position is not None
    if s_r2 is not None:
        wr = noise.rotation * ell if noise.rotation is not None else math.sqrt(s_r2)
        white["rotation"], shown["rotation"], red["rotation"] = wr, wr / ell, R_r
        stated = stated and noise.rotation is not None
    return white, shown, red, "stated" if stated else "estimated"


def position_noise(problem, sigma) -> np.ndarray:
    """Noise covariance ``(3, 3)`` of one new position measurement, rows whitened by file
    covariances (the mean position block times the variance factor)."""
    ms = problem.measurements
    return sigma["whitened"] ** 2 * np.mean(np.asarray(ms.covariances)[:, :3, :3], axis=0)


def group_covariances(groups, white) -> dict:
    """Row covariance ``Sigma_g = s_g^2 I`` ``(k_g, k_g)`` of each group (whitened units).

    Isotropic: a shape ``3 S_g / tr(S_g)`` from the residuals' scatter ``S_g`` was tried on the
    UR10e camera and TIAGo data and predicted held-out errors worse (mean NEES/3 1.1-1.9 against
    1.0-1.4, docs/uncertainty.md): 20-30 poses do not fix an anisotropy that holds out of sample.
    """
    return {g: white[g] ** 2 * np.eye(int(mask.sum())) for g, mask in groups}


def noise_factors(problem, x, c, groups, shape, data_jacobian=None) -> tuple:
    """``(R, [R_g])``: triangular factors ``(n_x, n_x)`` of the column-scaled whitened data
    Jacobian and of each group's rows times ``L_g^T`` (``Sigma_g = L_g L_g^T``), blockwise.

    With one group of isotropic rows ``R_g = sigma R``, and ``data_jacobian`` (any ``(k, n_x)``
    matrix with the data Jacobian's ``J^T J``, e.g. the solver's compressed ``[R; 0]``) spares
    the pass over the data."""
    n = problem.n_x
    if len(groups) == 1 and data_jacobian is not None and np.all(np.isfinite(data_jacobian)):
        R = np.linalg.qr(np.asarray(data_jacobian) * c[None, :], mode="r")
        R = np.vstack([R, np.zeros((n - R.shape[0], n))]) if R.shape[0] < n else R
        return R, [np.sqrt(shape[groups[0][0]][0, 0]) * R]
    roots = {g: np.linalg.cholesky(S) for g, S in shape.items()}
    total, parts = BlockQR(n), {g: BlockQR(n) for g, _ in groups}
    for a, b, _, J in problem.data_blocks(x):
        Js = (J * c[None, :]).reshape(b - a, problem.rows_per_pose, -1)
        total.add(Js.reshape(-1, n))
        for g, mask in groups:  # L_g^T J_g: sum_i J_gi^T Sigma_g J_gi = (R_g)^T R_g
            parts[g].add(np.einsum("ba,pbn->pan", roots[g], Js[:, mask]).reshape(-1, n))
    return total.R, [parts[g].R for g, _ in groups]
