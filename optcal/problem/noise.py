"""Measurement noise of a calibration problem and the "fit far above the noise" test.

:class:`NoiseModel` holds the measurement uncertainties a user states (``--sigma-position``,
``--sigma-rotation``): one standard deviation per position component (robot length unit) and
per rotation-vector component (radians). They weight the rows (a rotation row counts
``sigma_position / sigma_rotation`` times a position row, :attr:`NoiseModel.rotation_scale`)
and fix the a-priori variance factor of the reported standard deviations
(:func:`optcal.problem.statistics.standard_deviations`). Unstated components are estimated
from the residuals (:mod:`optcal.problem.variance_components`).

A fit far above the noise (issue 11 item 5d) is classified by :func:`far_above_noise`. The
test is on the **median** per-pose error (robust to a few outliers, which the robust losses
handle; a wrong local minimum or a wrong set-up raises the error of most poses):

* with a stated sigma: the median per-pose position error norm exceeds
  ``NOISE_FACTOR * CHI3_MEDIAN * sigma_position`` (``CHI3_MEDIAN = 1.5382``, the median of the
  norm of a 3-vector of independent ``N(0, sigma^2)`` components; ``NOISE_FACTOR = 10``); likewise
  the rotation error angle against ``sigma_rotation``. A fit 10 times the stated noise is not
  explained by noise for any number of poses;
* without one (absolute ceilings, far above any working measurement set-up): the median
  position error exceeds ``LENGTH_CEILING = 1 %`` of the characteristic length ``L`` (17.8 mm on
  a UR10e), or the median rotation error exceeds ``ANGLE_CEILING = 0.05 rad`` (2.9 deg);
* always: any pose's rotation error above ``pi / 2`` (the rotation residual
  ``vee(skew(R_meas^T R))`` is not monotonic beyond 90 degrees, so such a pose is a wrong basin,
  e.g. a measurement frame started 180 degrees off).

Such a fit gets status ``local_minimum`` (not ``converged``) and a one-line warning.

A few poses far off the rest while the median is fine are outliers, not a wrong basin
(:func:`outlier_poses`): a pose whose position error exceeds ``OUTLIER_FACTOR = 8`` times the
median per-pose error (with noise, ``8 x median = 12.3 sigma`` per component: never noise, for
any number of poses) is named, so that a least-squares fit they pull says so.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kinematics import rotation_angle
from ..measurement_types.registry import rotation_rows

NOISE_FACTOR = 10.0
CHI3_MEDIAN = 1.5382
LENGTH_CEILING = 0.01
OUTLIER_FACTOR = 8.0
EXACT_FIT = 1e-9
"""Median per-pose error, relative to ``L``, below which a fit is exact (no outlier test)."""
ANGLE_CEILING = 0.05
WRONG_BASIN_ANGLE = math.pi / 2


@dataclass(frozen=True)
class NoiseModel:
    """Stated measurement standard deviations (None = not stated, estimated from residuals).

    Attributes
    ----------
    position : float or None
        Per position component, robot length unit.
    rotation : float or None
        Per rotation-vector component, radians.
    """

    position: float | None = None
    rotation: float | None = None

    @property
    def rotation_scale(self) -> float | None:
        """Weight of the rotation rows relative to the position rows (length per radian)."""
        if self.position is None or self.rotation is None:
            return None
        return self.position / self.rotation


def per_pose_errors(problem, x):
    """Position error norms ``(M,)`` (length unit) and rotation error angles ``(M,)`` (rad) or None."""
    raw = problem.raw_residual(x)
    pos = np.linalg.norm(raw[:, :3], axis=1)
    if not rotation_rows(problem.measure):
        return pos, None
    T = problem.predict_poses(x, problem.measurements.q)
    return pos, rotation_angle(np.asarray(problem.measurements.rotations), T[:, :3, :3])


def far_above_noise(problem, x, errors=None) -> str | None:
    """Why the fit at ``x`` is far above the measurement noise (see the module docstring), or None.

    Parameters
    ----------
    problem : CalibrationProblem
    x : array_like, shape ``(n_x,)``
    errors : tuple, optional
        :func:`per_pose_errors` of ``problem`` at ``x`` when the caller has them.

    Returns
    -------
    str or None
        A one-line reason, e.g. ``"median rotation error 179 deg (pose 3 at 180 deg) ..."``.
    """
    noise = problem.noise
    robot = problem.layout.robot
    pos, rot = per_pose_errors(problem, x) if errors is None else errors
    if not (math.isfinite(float(pos.sum())) and (rot is None or math.isfinite(float(rot.sum())))):
        return None  # a diverged fit has its own status (errors are >= 0: a finite sum, finite entries)
    lu, au, af = robot.length_unit, robot.angle_unit, robot.angle_factor
    med = median(pos)
    if noise.position is not None:
        limit, what = NOISE_FACTOR * CHI3_MEDIAN * noise.position, f"{NOISE_FACTOR:g} x the stated noise"
    else:
        limit, what = LENGTH_CEILING * robot.characteristic_length(), f"{LENGTH_CEILING:.0%} of L"
    if med > limit:
        return (f"median position error {med:.4g} {lu} is above {limit:.4g} {lu} ({what}): a local "
                f"minimum or a wrong set-up (frames, units, robot file)")
    if rot is None:
        return None
    worst = int(np.argmax(rot))
    if rot[worst] > WRONG_BASIN_ANGLE:
        return (f"rotation error {rot[worst] * af:.4g} {au} at data row {worst + 1} is above 90 deg: "
                f"a wrong basin (measurement or tool frame far from its start)")
    med_r = median(rot)
    if noise.rotation is not None:
        limit, what = NOISE_FACTOR * CHI3_MEDIAN * noise.rotation, f"{NOISE_FACTOR:g} x the stated noise"
    else:
        limit, what = ANGLE_CEILING, f"{ANGLE_CEILING:g} rad"
    if med_r > limit:
        return (f"median rotation error {med_r * af:.4g} {au} is above {limit * af:.4g} {au} ({what}): "
                f"a local minimum or a wrong set-up")
    return None


def outlier_poses(problem, pos) -> tuple[np.ndarray, float]:
    """Poses whose position error is far above the others' (module docstring).

    Parameters
    ----------
    problem : CalibrationProblem
    pos : ndarray, shape ``(M,)``
        Per-pose position error norms (:func:`per_pose_errors`).

    Returns
    -------
    indices : ndarray of int
        0-based poses above ``OUTLIER_FACTOR`` times the median (none for an exact fit).
    med : float
        The median per-pose error.
    """
    med = median(pos)
    floor = EXACT_FIT * problem.layout.robot.characteristic_length()
    if not (math.isfinite(med) and med > floor):
        return np.zeros(0, dtype=int), med
    return np.flatnonzero(pos > OUTLIER_FACTOR * med), med


def median(values) -> float:
    """``np.median`` of finite ``values`` ``(M,)`` (the same value, from ``np.partition``, without
    the dispatch of ``np.median``, which costs more than the rest of the test for small ``M``)."""
    a = np.asarray(values, dtype=float).ravel()
    k = a.size // 2
    if a.size % 2:
        return float(np.partition(a, k)[k])
    lo, hi = np.partition(a, (k - 1, k))[k - 1:k + 1]
    return float((lo + hi) / 2.0)
