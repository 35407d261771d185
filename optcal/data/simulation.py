"""The one measurement simulator: what an instrument reads from a true robot.

:func:`measure_robot` (studies: joint and measurement noise models per stream, forward kinematics
by the compiled CasADi kinematics); :func:`simulate_measurements` calls it with a layout, true
errors and Gaussian noise (tests, examples). Separate from :mod:`optcal.data.measurements` so that
reading a measurement file loads neither CasADi nor scipy.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ..kinematics import kinematics_for
from .measurements import MeasurementSet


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
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    Q_act = Q if joint_noise is None else Q + joint_noise.sample(rng_joint, Q.shape)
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
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    return measure_robot(layout.robot, layout.expand(dp), q, rotations=rotations,
                         position_noise=GaussianNoise(position_noise) if position_noise else None,
                         rotation_noise=GaussianNoise(rotation_noise) if rotation_noise else None,
                         rng_meas=rng, source=source, kinematics=kinematics_for(layout))
