"""Position / rotation weighting from the fit's own residuals: variance-component estimation.

Pose data have two groups of rows with different, usually unknown, noise: position rows
(``sigma_p``, robot length unit) and rotation rows (``sigma_r``, radians). The problem weights a
rotation row by ``ell`` (:attr:`CalibrationProblem.rotation_scale`), which is right when
``ell = sigma_p / sigma_r``. A fixed ``ell = L`` (one radian as one characteristic length)
over-weights rotations from a camera, whose rotations are the precise part.

Estimation (Foerstner's simplified, iterated variance-component estimate; Foerstner 1979,
"Ein Verfahren zur Schaetzung von Varianz- und Kovarianzkomponenten", AVN 86; Koch, "Parameter
Estimation and Hypothesis Testing in Linear Models", section 3.6). At the solution ``x`` of the
current weighting, with ``A`` the whitened data Jacobian on the identifiable columns and the hat
matrix ``H = A (A^T A)^-1 A^T``, the redundancy numbers ``r_i = 1 - H_ii`` sum over group ``g``
to ``R_g`` (``R_p + R_r = n_data - rank``), and

    ``s_g^2 = ||v_g||^2 / R_g``          (``v_g`` the whitened residual rows of group ``g``)

estimates the variance of group ``g``'s whitened rows: ``sigma_p^2`` for position rows and
``ell^2 sigma_r^2`` for rotation rows. The new weight is ``ell = s_p / (s_r / ell)``; the problem
is solved again from the previous solution until ``ell`` changes by less than :data:`RTOL`
(relative) - a fixed point where each group's residual matches its redundancy. A stated
``sigma`` is held, and only the other is estimated; with both stated nothing is estimated.
Rows with covariances from the file are never re-weighted.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .. import linalg
from ..blockqr import BlockQR
from ..measurement_types.registry import rotation_rows
from .calibration import CalibrationProblem

RTOL = 1e-3
MAX_ROUNDS = 12
MIN_REDUNDANCY = 1.0


@dataclass(frozen=True)
class VarianceComponents:
    """Noise levels behind a fit's weighting.

    Attributes
    ----------
    sigma_position : float or None
        Per position component, robot length unit.
    sigma_rotation : float or None
        Per rotation component, radians (pose data).
    rotation_scale : float or None
        Weight ``ell`` of the rotation rows used for the final fit (length per radian).
    source : str
        ``'stated'``, ``'estimated'`` (variance-component estimation), ``'a posteriori'``
        (position data: the residual's variance factor) or ``'covariances'`` (from the file).
    rounds : int
        Fits made (1 when nothing was re-weighted).
    converged : bool
        The fixed point was reached within :data:`RTOL`.
    redundancy : dict
        ``{'position': R_p, 'rotation': R_r}`` at the final fit.
    iterations : int
        Solver iterations of all the fits (the final result's ``iterations`` counts its own
        fit only, which starts at the previous fit's solution).
    """

    sigma_position: float | None
    sigma_rotation: float | None
    rotation_scale: float | None
    source: str
    rounds: int = 1
    converged: bool = True
    redundancy: dict = dataclasses.field(default_factory=dict)
    iterations: int = 0

    def to_dict(self, robot) -> dict:
        """JSON form, sigmas in the robot file's units."""
        def fin(v, f=1.0):
            return None if v is None or not math.isfinite(v) else float(v) * f

        return {"source": self.source, "sigma_position": fin(self.sigma_position),
                "sigma_rotation": fin(self.sigma_rotation, robot.angle_factor),
                "rotation_scale": fin(self.rotation_scale), "rounds": self.rounds,
                "converged": self.converged, "iterations": self.iterations,
                "redundancy": {k: fin(v) for k, v in self.redundancy.items()},
                "units": {"sigma_position": robot.length_unit, "sigma_rotation": robot.angle_unit}}


def group_variances(problem, x):
    """``(s_p^2, s_r^2, R_p, R_r)`` of the whitened data rows at ``x`` (see the module docstring).

    ``s_r^2`` and ``R_r`` are None for position data. Evaluated over pose blocks (memory
    ``O(block)``): position data need only ``||v||^2`` (``R_p = n_data - rank``, the trace of the
    hat matrix of full-column-rank ``A``); pose data get ``H_ii = ||A_i R^-1||^2`` with ``R`` the
    blockwise triangular factor of ``A`` (:class:`optcal.blockqr.BlockQR`).
    """
    kept = problem.kept_variable_indices
    if not rotation_rows(problem.measure):
        r = problem.data_residual(x)
        R_p, S_p = float(problem.n_data - len(kept)), float(r @ r)
        return S_p / max(R_p, 1e-300), None, R_p, None
    acc = BlockQR(len(kept))
    for _, _, _, J in problem.data_blocks(x):
        acc.add(J[:, kept])
    R = acc.R
    red, v2 = np.zeros(2), np.zeros(2)
    for a, b, r, J in problem.data_blocks(x):
        Z = linalg.solve_triangular(R, J[:, kept].T, trans="T", check_finite=False)
        h = np.sum(Z * Z, axis=0).reshape(b - a, -1)  # diagonal of the hat matrix, per pose row
        rr = (r * r).reshape(b - a, -1)
        red += [(1.0 - h[:, :3]).sum(), (1.0 - h[:, 3:]).sum()]
        v2 += [rr[:, :3].sum(), rr[:, 3:].sum()]
    (R_p, R_r), (S_p, S_r) = map(float, red), map(float, v2)
    return S_p / max(R_p, 1e-300), S_r / max(R_r, 1e-300), R_p, R_r


def _sigmas(noise, s_p2, s_r2, ell):
    """``(sigma_p, sigma_r)``: the stated sigma where ``noise`` has one, else the group estimate.

    ``sigma_r`` is None when ``s_r2`` is (position data); ``ell`` is the current rotation weight.
    """
    sp = noise.position if noise.position is not None else math.sqrt(s_p2)
    if s_r2 is None:
        return sp, None
    return sp, noise.rotation if noise.rotation is not None else math.sqrt(s_r2) / ell


def with_rotation_scale(problem, rotation_scale: float):
    """The same problem with rotation rows weighted ``rotation_scale`` (shares the analysis)."""
    return CalibrationProblem(problem.layout, problem.measurements, problem.measure, problem.formulation,
                              backend=problem.backend_name, rotation_scale=rotation_scale,
                              analysis=problem.analysis, noise=problem.noise, start=problem.frame_start)


def solve_weighted(problem, solve, rebuild=with_rotation_scale):
    """Solve ``problem`` with rotation rows weighted by the (stated or estimated) noise ratio.

    Parameters
    ----------
    problem : CalibrationProblem
        Its :attr:`noise` holds the stated sigmas (None = estimate).
    solve : callable ``(problem, x0 or None) -> Result``
    rebuild : callable ``(problem, rotation_scale) -> CalibrationProblem``
        The same problem with another rotation weight (default :func:`with_rotation_scale`).

    Returns
    -------
    result : Result
        Of the final fit.
    problem : CalibrationProblem
        The final (re-weighted) problem.
    components : VarianceComponents
    """
    noise = problem.noise
    result = solve(problem, None)
    if problem.measurements.covariances is not None:
        return result, problem, VarianceComponents(None, None, None, "covariances",
                                                   iterations=result.iterations)
    s_p2, s_r2, R_p, R_r = group_variances(problem, result.x)
    if not rotation_rows(problem.measure):
        src = "stated" if noise.position is not None else "a posteriori"
        sp, _ = _sigmas(noise, s_p2, None, None)
        return result, problem, VarianceComponents(sp, None, None, src, redundancy={"position": R_p},
                                                   iterations=result.iterations)
    if noise.rotation_scale is not None:
        return result, problem, VarianceComponents(noise.position, noise.rotation, problem.rotation_scale,
                                                   "stated", redundancy={"position": R_p, "rotation": R_r},
                                                   iterations=result.iterations)
    return iterate_weights(problem, result, noise, problem.rotation_scale, group_variances, rebuild, solve,
                           first=(s_p2, s_r2, R_p, R_r))


def iterate_weights(problem, result, noise, ell: float, variances, rebuild, solve, first=None):
    """The fixed point of the rotation weight (module docstring), from a first fit ``result``.

    Parameters
    ----------
    problem
        A problem whose rotation rows are weighted ``ell`` (length per radian).
    result
        Its solution (``x``, ``status``, ``iterations``).
    noise : NoiseModel
        The stated sigmas (a stated one is held).
    ell : float
    variances : callable ``(problem, x) -> (s_p^2, s_r^2, R_p, R_r)``
        Group variances of the position rows (length unit squared) and the rotation rows (times
        ``ell^2``), with their redundancies (:func:`group_variances`).
    rebuild : callable ``(problem, ell) -> problem``
    solve : callable ``(problem, x0 or None) -> result``
    first : tuple, optional
        ``variances(problem, result.x)`` when already computed.

    Returns
    -------
    result, problem, VarianceComponents
        As :func:`solve_weighted`.
    """
    s_p2, s_r2, R_p, R_r = variances(problem, result.x) if first is None else first
    rounds, converged, iterations = 1, False, result.iterations
    while rounds < MAX_ROUNDS and result.status.ok and min(R_p, R_r) >= MIN_REDUNDANCY:
        sp, sr = _sigmas(noise, s_p2, s_r2, ell)
        if not (sp > 0 and sr > 0 and math.isfinite(sp / sr)):
            break
        new = sp / sr
        if abs(new - ell) <= RTOL * ell:
            converged = True
            break
        problem, ell = rebuild(problem, new), new
        result = solve(problem, result.x if result.x.shape == (problem.n_x,) else None)
        rounds += 1
        iterations += result.iterations
        s_p2, s_r2, R_p, R_r = variances(problem, result.x)
    sp, sr = _sigmas(noise, s_p2, s_r2, ell)
    return result, problem, VarianceComponents(sp, sr, ell, "estimated", rounds, converged,
                                               {"position": R_p, "rotation": R_r}, iterations)
