"""Statistics of a solution: residual errors and identifiable combinations (the covariance and
standard deviations: :mod:`optcal.problem.uncertainty`).

All functions take a :class:`~optcal.problem.CalibrationProblem` and variables ``x`` ``(n_x,)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kinematics import kinematics_for, rotation_angle
from ..measurement_types.registry import rotation_rows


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
    if rotation_rows(problem.measure):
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
