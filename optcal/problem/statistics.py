"""Statistics of a solution: residual errors, identifiable combinations, standard deviations.

All functions take a :class:`~optcal.problem.CalibrationProblem` and variables ``x`` ``(n_x,)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kinematics import kinematics_for, rotation_angle


@dataclass(frozen=True)
class ResidualStats:
    """Errors of the calibrated model on a measurement set.

    Attributes
    ----------
    rms, mean, max : float
        Of the position error norm ``||f(q_i, p) - y_i||`` (robot length unit), unweighted.
    rotation_rms, rotation_mean, rotation_max : float or None
        Of the rotation error angle (robot angle unit), pose data only.
    n : int
        Number of measurements.
    """

    rms: float
    mean: float
    max: float
    rotation_rms: float | None = None
    rotation_mean: float | None = None
    rotation_max: float | None = None
    n: int = 0

    def to_dict(self) -> dict:
        out = {"rms": self.rms, "mean": self.mean, "max": self.max, "n": self.n}
        if self.rotation_rms is not None:
            out["rotation"] = {"rms": self.rotation_rms, "mean": self.rotation_mean, "max": self.rotation_max}
        return out


def _summary(e):
    """rms, mean and max of errors ``e`` ``(M,)`` (ndarray methods: no dispatch layer)."""
    e = np.asarray(e, dtype=float).ravel()
    n = e.size
    return math.sqrt(float(e @ e) / n), float(e.sum()) / n, float(e.max())


def residual_stats(layout, dp, measurements, rotations: bool = False) -> ResidualStats:
    """Position (and rotation) errors of the robot with errors ``dp`` ``(n,)`` on ``measurements``.

    Parameters
    ----------
    layout : ParameterLayout
    dp : array_like, shape ``(n,)``
        Internal units.
    measurements : MeasurementSet
    rotations : bool
        Also the rotation error angles (needs ``measurements.rotations``).
    """
    T = kinematics_for(layout).fk(measurements.q, layout.expand(dp))
    e = np.linalg.norm(T[:, :3, 3] - measurements.positions, axis=1)
    rms, mean, mx = _summary(e)
    if not rotations or measurements.rotations is None:
        return ResidualStats(rms, mean, mx, n=len(e))
    ang = rotation_angle(np.asarray(measurements.rotations), T[:, :3, :3]) * layout.robot.angle_factor
    r_rms, r_mean, r_max = _summary(ang)
    return ResidualStats(rms, mean, mx, r_rms, r_mean, r_max, n=len(e))


def problem_residual_stats(problem, x, position_errors=None) -> ResidualStats:
    """:func:`residual_stats` on the problem's own data, positions from its back end (cheaper);
    ``position_errors`` ``(M,)``: the per-pose position error norms at ``x`` when known."""
    if problem.measure == "pose":
        return residual_stats(problem.layout, problem.to_full(x), problem.measurements, rotations=True)
    e = np.linalg.norm(problem.raw_residual(x)[:, :3], axis=1) if position_errors is None else position_errors
    rms, mean, mx = _summary(e)
    return ResidualStats(rms, mean, mx, n=len(e))


def position_error_mean(problem, x, measurements) -> float:
    """Mean position error norm on ``measurements`` (validation), robot length unit."""
    P = problem.predict_positions(x, measurements.q)
    return float(np.mean(np.linalg.norm(P - measurements.positions, axis=1)))


def combination_values(problem, x) -> dict[str, float]:
    """Identifiable values ``combination[k] @ dp`` by kept name, in the robot file's units.

    For ``reduced`` these are the variables themselves (e.g. ``d3~ = d2 + d3``).
    """
    an = problem.analysis
    vals = an.combination @ problem.to_full(x)
    f = problem.file_factors[problem.kept_indices]
    return dict(zip(an.kept, (vals * f).tolist()))


def condition_number(problem, J_data) -> float:
    """``s_max / s_min`` of the column-scaled data Jacobian ``(n_data, n_x)`` (inf when singular).

    From the eigenvalues of ``Js^T Js`` when they are well separated from round-off
    (``l_min > 1e-12 l_max``, i.e. a condition number below 1e6, where that is accurate), else
    from the singular values of ``Js``.
    """
    Js = J_data * problem.column_scales[None, :]
    lam = np.linalg.eigvalsh(Js.T @ Js)
    if lam[0] > 1e-12 * lam[-1] > 0:
        return float(np.sqrt(lam[-1] / lam[0]))
    s = np.linalg.svd(Js, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def standard_deviations(problem, x, r_data, J_data) -> dict[str, float]:
    """Gauss-Newton standard deviations on the identifiable subspace, file units.

    ``Cov = sigma^2 (J_K^T J_K)^{-1}`` with ``J_K`` the data Jacobian ``(n_data, n_x)`` (or its
    compressed ``[R; 0]`` with ``r_data`` compressed alike, :mod:`optcal.problem.reduction`) on the
    kept (identifiable) columns at ``x``, ``sigma^2 = ||r_data||^2 / (n_data - rank)`` (a posteriori),
    or ``sigma_position^2`` when the problem's :class:`~optcal.problem.noise.NoiseModel` states it
    (a priori; rotation rows are weighted ``sigma_position / sigma_rotation``). These are
    the standard deviations of the identifiable combinations (kept names).

    Returns
    -------
    dict
        ``{kept name: std}``; empty when ``n_data <= rank`` or ``J_K^T J_K`` is singular.
    """
    an = problem.analysis
    JK = np.asarray(J_data)[:, problem.kept_variable_indices]
    cols = an.kept
    dof = problem.n_data - len(cols)  # J_data may be the compressed [R; 0] (problem.reduction)
    if dof <= 0:
        return {}
    stated = problem.noise.position
    if stated is not None and problem.measurements.covariances is None:
        sigma2 = float(stated) ** 2  # a-priori: rows are in position units (rotation rows x ell)
    else:
        sigma2 = float(np.asarray(r_data) @ np.asarray(r_data)) / dof
    try:
        cov = sigma2 * np.linalg.inv(JK.T @ JK)
    except np.linalg.LinAlgError:
        return {}
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None)) * problem.file_factors[problem.kept_indices]
    if not np.all(np.isfinite(std)):
        return {}
    return {name: float(s) for name, s in zip(an.kept, std)}
