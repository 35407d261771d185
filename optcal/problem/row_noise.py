"""The noise of the data rows behind a covariance (:mod:`.uncertainty`), and its factors.

Row noise ``Sigma_v`` is block diagonal per group of rows (position rows, rotation rows) with the
variance-component estimate ``s_g^2 = ||v_g||^2 / R_g`` of
:func:`optcal.problem.variance_components.group_variances` (``R_g`` the groups' redundancy
numbers), or the stated sigma where the problem's :class:`~optcal.problem.noise.NoiseModel` has
one; rows whitened by file covariances share one a-posteriori variance factor.

:func:`fit_camera_noise`: the per-row noise of a camera at the frame's origin (depth and lateral
standard deviations growing with the distance), fitted to leave-one-out errors and tested against
isotropic noise by the likelihood ratio (docs/uncertainty.md section 3a).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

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


CAMERA_TEST_LEVEL = 0.05
"""Level of the likelihood-ratio test that selects :class:`CameraNoise` over isotropic noise."""


def camera_covariances(positions, los, lateral, los_power, lateral_power, reference) -> np.ndarray:
    """Per-row noise ``(K, 3, 3)`` of a sensor at the origin of the measurement frame (a camera).

    ``S(p) = sigma_los(d)^2 u u^T + sigma_lat(d)^2 (I - u u^T)``, ``u = p / d`` the line of sight,
    ``d = |p|``, ``sigma_los(d) = los (d / reference)^los_power`` (depth: power 2 for stereo, 1 for
    a board's PnP), ``sigma_lat(d) = lateral (d / reference)^lateral_power`` (power 1 for pixels).

    Parameters
    ----------
    positions : array_like, shape ``(K, 3)``
        Positions in the sensor's frame (robot length unit).
    los, lateral, reference : float
        Standard deviations at distance ``reference`` (length unit).
    los_power, lateral_power : float

    Returns
    -------
    ndarray, shape ``(K, 3, 3)``
    """
    P = np.asarray(positions, dtype=float)
    d = np.maximum(np.linalg.norm(P, axis=1), 1e-300)
    u = P / d[:, None]
    uu = np.einsum("ki,kj->kij", u, u)
    s_l = (los * (d / reference) ** los_power) ** 2
    s_t = (lateral * (d / reference) ** lateral_power) ** 2
    return s_l[:, None, None] * uu + s_t[:, None, None] * (np.eye(3)[None] - uu)


@dataclass(frozen=True)
class CameraNoise:
    """The camera noise of :func:`camera_covariances` fitted to leave-one-out errors, and its test.

    Attributes
    ----------
    los, lateral, los_power, lateral_power, reference : float
        The fitted model (:func:`camera_covariances`).
    isotropic : float
        The null model's ``s`` (``S = s^2 I``), same likelihood.
    statistic : float
        ``2 (nll_isotropic - nll_camera)``, chi-square with 3 degrees of freedom under the null.
    p_value : float
    """

    los: float
    lateral: float
    los_power: float
    lateral_power: float
    reference: float
    isotropic: float
    statistic: float
    p_value: float

    @property
    def selected(self) -> bool:
        """The isotropic noise is rejected at :data:`CAMERA_TEST_LEVEL`."""
        return self.p_value < CAMERA_TEST_LEVEL

    def covariances(self, positions) -> np.ndarray:
        """``S(p)`` ``(K, 3, 3)`` at ``positions`` ``(K, 3)`` (the camera model, selected or not)."""
        return camera_covariances(positions, self.los, self.lateral, self.los_power, self.lateral_power,
                                  self.reference)


def chi2_3_sf(x: float) -> float:
    """``P(chi2_3 > x)`` (closed form, no scipy.stats)."""
    x = max(float(x), 0.0)
    return math.erfc(math.sqrt(x / 2.0)) + math.sqrt(2.0 * x / math.pi) * math.exp(-x / 2.0)


def _gauss_nll(errors, covariances) -> float:
    sign, logdet = np.linalg.slogdet(covariances)
    if np.any(sign <= 0):
        return math.inf
    z = np.einsum("ki,ki->k", errors, np.linalg.solve(covariances, errors[..., None])[..., 0])
    return float(0.5 * np.sum(logdet + z))


def fit_camera_noise(errors, parameter_covariances, positions) -> CameraNoise:
    """Maximum-likelihood camera noise of leave-one-out errors, tested against isotropic noise.

    ``e_(i) ~ N(0, P_i + S(p_i))`` with ``P_i`` the part of the leave-one-out error's covariance
    that the parameter estimate contributes (:func:`optcal.problem.model_error.loo_position_errors`
    minus the noise) and ``S`` either ``s^2 I`` (one variance component: the isotropic noise and
    model error) or :func:`camera_covariances` (four: ``los``, ``lateral`` and their powers of the
    distance; ``reference`` the geometric mean distance). The leave-one-out errors are the
    training rows' own, so nothing of held-out rows enters. The likelihood-ratio statistic is
    chi-square with 3 degrees of freedom when the noise is isotropic.

    Parameters
    ----------
    errors : array_like, shape ``(K, 3)``
    parameter_covariances : array_like, shape ``(K, 3, 3)``
    positions : array_like, shape ``(K, 3)``
        The rows' positions in the sensor frame.

    Returns
    -------
    CameraNoise
    """
    from scipy.optimize import minimize, minimize_scalar  # only when a camera model is asked for

    E = np.asarray(errors, dtype=float)
    Pc = np.asarray(parameter_covariances, dtype=float)
    P = np.asarray(positions, dtype=float)
    d0 = float(np.exp(np.mean(np.log(np.maximum(np.linalg.norm(P, axis=1), 1e-300)))))
    scale = math.sqrt(max(float(np.mean(np.sum(E ** 2, axis=1))) / 3.0, 1e-300))
    E, Pc = E / scale, Pc / scale ** 2  # unit scale: the optimizer's tolerances are relative

    def nll_camera(t):
        return _gauss_nll(E, Pc + camera_covariances(P, math.exp(t[0]), math.exp(t[1]), t[2], t[3], d0))

    iso = minimize_scalar(lambda ls: _gauss_nll(E, Pc + math.exp(2 * ls) * np.eye(3)[None]),
                          bounds=(-12.0, 3.0), method="bounded", options={"xatol": 1e-9})
    t0 = np.array([iso.x, iso.x, 0.0, 0.0])
    cam = minimize(nll_camera, t0, method="Nelder-Mead",
                   options={"xatol": 1e-7, "fatol": 1e-9, "maxiter": 4000, "maxfev": 8000})
    best = cam.x if cam.fun < iso.fun else t0
    stat = max(2.0 * (iso.fun - min(cam.fun, iso.fun)), 0.0)
    return CameraNoise(math.exp(best[0]) * scale, math.exp(best[1]) * scale, float(best[2]), float(best[3]), d0,
                       math.exp(iso.x) * scale, stat, chi2_3_sf(stat))
