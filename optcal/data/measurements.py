"""Measurement sets: joint values and measured tool poses, in optcal's internal units.

A :class:`MeasurementSet` is an immutable value (arrays are read-only copies). Units:

* ``q`` ``(M, N)``: joint values, radians (revolute) or the robot's length unit (prismatic);
* ``positions`` ``(M, 3)``: measured tool position in the measurement (base) frame, robot
  length unit;
* ``rotations`` ``(M, 3, 3)`` or None: measured tool orientation ``R_meas`` (rotation matrices);
* ``weights`` ``(M,)`` or None: per-sample weights ``w_i > 0`` (the residual of pose ``i`` is
  multiplied by ``sqrt(w_i)``);
* ``covariances`` ``(M, r, r)`` or None: per-sample measurement covariance, ``r = 3`` for
  position data or ``6`` (position rows then rotation rows, length unit and radians) for pose
  data; the residual of pose ``i`` is whitened by ``L_i^{-1}`` with ``Sigma_i = L_i L_i^T``.

:func:`measure_robot` is the one measurement simulator (studies: joint and measurement noise
models per stream); :func:`simulate_measurements` calls it with a layout, true errors and
Gaussian noise (tests, examples).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DataError


def _frozen(a, shape_tail, name, source, allow_none=True):
    """A read-only float copy of ``a`` with shape ``(M, *shape_tail)`` (None in the tail = any)."""
    if a is None:
        if allow_none:
            return None
        raise DataError(f"measurement set '{source}', field '{name}': missing")
    arr = np.array(a, dtype=float, copy=True)
    if arr.ndim != 1 + len(shape_tail) or any(t is not None and s != t for s, t in zip(arr.shape[1:], shape_tail)):
        want = ", ".join(["M"] + ["*" if t is None else str(t) for t in shape_tail])
        raise DataError(f"measurement set '{source}', field '{name}': expected shape ({want}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise DataError(f"measurement set '{source}', field '{name}': non-finite values")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class MeasurementSet:
    """Joint values and measured tool poses of ``M`` measurements (internal units).

    Attributes
    ----------
    q : ndarray, shape ``(M, N)``
    positions : ndarray, shape ``(M, 3)``
    rotations : ndarray, shape ``(M, 3, 3)``, or None
    weights : ndarray, shape ``(M,)``, or None
    covariances : ndarray, shape ``(M, r, r)`` with ``r`` in {3, 6}, or None
    source : str
        Where the data came from (file path or ``'simulated'``), used in messages.
    """

    q: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray | None = None
    weights: np.ndarray | None = None
    covariances: np.ndarray | None = None
    source: str = "<memory>"

    def __post_init__(self):
        src = self.source
        q = _frozen(self.q, (None,), "q", src, allow_none=False)
        pos = _frozen(self.positions, (3,), "positions", src, allow_none=False)
        rot = _frozen(self.rotations, (3, 3), "rotations", src)
        w = _frozen(self.weights, (), "weights", src)
        cov = _frozen(self.covariances, (None, None), "covariances", src)
        m = q.shape[0]
        for name, arr in (("positions", pos), ("rotations", rot), ("weights", w), ("covariances", cov)):
            if arr is not None and arr.shape[0] != m:
                raise DataError(f"measurement set '{src}', field '{name}': {arr.shape[0]} rows, "
                                f"expected {m} (one per joint vector)")
        if w is not None and np.any(w <= 0):
            raise DataError(f"measurement set '{src}', field 'weights': row {int(np.argmax(w <= 0)) + 1}: "
                            f"expected a positive weight")
        if cov is not None:
            if cov.shape[1] != cov.shape[2] or cov.shape[1] not in (3, 6):
                raise DataError(f"measurement set '{src}', field 'covariances': expected shape "
                                f"(M, 3, 3) or (M, 6, 6), got {cov.shape}")
            try:
                np.linalg.cholesky(cov)
            except np.linalg.LinAlgError:
                raise DataError(f"measurement set '{src}', field 'covariances': not symmetric "
                                f"positive definite") from None
        for name, arr in (("q", q), ("positions", pos), ("rotations", rot), ("weights", w),
                          ("covariances", cov)):
            object.__setattr__(self, name, arr)

    @property
    def n_poses(self) -> int:
        return int(self.q.shape[0])

    @property
    def has_rotations(self) -> bool:
        return self.rotations is not None

    def targets(self, measure: str) -> np.ndarray:
        """Measured values in the layout of :meth:`RobotKinematics.residuals`.

        Returns
        -------
        ndarray, shape ``(M, 3)`` for 'position', ``(M, 12)`` for 'pose' (position, then
        ``R_meas`` column-major).
        """
        if measure == "position":
            return np.asarray(self.positions)
        if self.rotations is None:
            raise DataError(f"measurement set '{self.source}': pose identification needs "
                            f"orientations (rx,ry,rz or qw,qx,qy,qz columns)")
        rot = np.asarray(self.rotations).transpose(0, 2, 1).reshape(-1, 9)  # column-major
        return np.hstack([self.positions, rot])

    def subset(self, index) -> "MeasurementSet":
        """The measurements ``index`` (array of ints or a boolean mask), same source."""
        idx = np.asarray(index)

        def pick(a):
            return None if a is None else np.asarray(a)[idx]

        return MeasurementSet(pick(self.q), pick(self.positions), pick(self.rotations), pick(self.weights),
                              pick(self.covariances), self.source)


class GaussianNoise:
    """Zero-mean Gaussian noise of standard deviation ``sigma`` (per axis), a noise model of
    :func:`measure_robot` (any object with ``sample(rng, shape)`` is one)."""

    def __init__(self, sigma: float):
        self.sigma = float(sigma)

    def sample(self, rng: np.random.Generator, shape) -> np.ndarray:
        return rng.normal(0.0, self.sigma, shape)


def measure_robot(robot, p_true, Q, *, rotations: bool, joint_noise=None, position_noise=None,
                  rotation_noise=None, rng_joint=None, rng_meas=None, source: str = "simulated",
                  kinematics=None) -> MeasurementSet:
    """The one measurement simulator: what an instrument reads from the true robot.

    The robot reaches ``Q_act = Q + e_q`` and the instrument reads its tool position plus
    ``e_y`` and (``rotations``) its orientation times a small end-frame rotation
    ``exp([e_r])``; forward kinematics by the compiled CasADi kinematics
    (:func:`optcal.kinematics.kinematics_for`).

    Parameters
    ----------
    robot : Robot
    p_true : array_like, shape ``(n_kin,)``
        Kinematic vector of the true robot (:func:`optcal.model.kinematic_vector` layout).
    Q : array_like, shape ``(M, N)``
        Commanded joint values, internal units (what the set records).
    rotations : bool
        Also record the tool orientations.
    joint_noise, position_noise, rotation_noise : noise model, optional
        Objects with ``sample(rng, shape)`` (:class:`GaussianNoise`,
        :class:`optcal.study.spec.Distribution`); None = none. Rotation noise is a rotation
        vector (radians, end frame) per pose.
    rng_joint, rng_meas : numpy.random.Generator, optional
        Streams of the joint noise and of the measurement noise (position first, then rotation).
    source : str
        Name of the set in messages.
    kinematics : RobotKinematics, optional
        The kinematics to use (default ``kinematics_for(robot, base=True, tool=True)``).

    Returns
    -------
    MeasurementSet
    """
    from scipy.spatial.transform import Rotation

    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    Q_act = Q if joint_noise is None else Q + joint_noise.sample(rng_joint, Q.shape)
    from ..kinematics import kinematics_for  # CasADi: loaded on use (optcal starts without numerics)

    kin = kinematics_for(robot, base=True, tool=True) if kinematics is None else kinematics
    T = kin.fk(Q_act, p_true)
    pos = T[:, :3, 3].copy()
    if position_noise is not None:
        pos += position_noise.sample(rng_meas, pos.shape)
    rot = None
    if rotations:
        rot = T[:, :3, :3].copy()
        if rotation_noise is not None:
            rot = rot @ Rotation.from_rotvec(rotation_noise.sample(rng_meas, (len(Q), 3))).as_matrix()
    return MeasurementSet(Q, pos, rot, source=source)


def simulate_measurements(layout, q, dp, *, rotations: bool = True, position_noise: float = 0.0,
                          rotation_noise: float = 0.0, seed=0, source: str = "simulated") -> MeasurementSet:
    """Measurements of the robot with errors ``dp`` at joint values ``q`` (:func:`measure_robot`
    with Gaussian measurement noise).

    Parameters
    ----------
    layout : ParameterLayout
        The errors' layout (base/tool frames included when calibrated).
    q : array_like, shape ``(M, N)``
        Joint values, internal units.
    dp : array_like, shape ``(layout.n,)``
        True errors, internal units.
    rotations : bool
        Also record the tool orientations.
    position_noise : float
        Standard deviation of Gaussian noise per position coordinate (length unit).
    rotation_noise : float
        Standard deviation of a Gaussian small rotation (radians per axis, end frame).
    seed : int or numpy.random.Generator

    Returns
    -------
    MeasurementSet
    """
    from ..kinematics import kinematics_for

    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    return measure_robot(layout.robot, layout.expand(dp), q, rotations=rotations,
                         position_noise=GaussianNoise(position_noise) if position_noise else None,
                         rotation_noise=GaussianNoise(rotation_noise) if rotation_noise else None,
                         rng_meas=rng, source=source, kinematics=kinematics_for(layout))


def check_pose_count(ms: MeasurementSet, layout, measure: str) -> None:
    """DataError naming the measurement file when its poses give fewer equations than parameters.

    Parameters
    ----------
    ms : MeasurementSet
    layout : ParameterLayout
        The parameters to identify (``layout.n`` of them).
    measure : {'position', 'pose'}
        3 or 6 equations per pose.
    """
    from ..errors import DataError, where

    rows = 3 if measure == "position" else 6
    m = len(ms.q)
    if m * rows < layout.n:
        raise DataError(f"{where('measurement file', ms.source)}: {m} poses x {rows} {measure} rows = "
                        f"{m * rows} equations < {layout.n} parameters of robot file "
                        f"'{layout.robot.source}' (use at least {-(-layout.n // rows)} poses)")
