"""Elementary homogeneous transforms for numpy batches, shapes ``(..., 3, 3)`` / ``(..., 4, 4)``.

All angles are radians. ``rpy`` follows URDF: ``R = Rz(yaw) Ry(pitch) Rx(roll)``. numpy only:
the CasADi twins (``sx_trans``, ``sx_rot``, ``sx_frame``, ``sx_link``) are in
:mod:`optcal.kinematics.sx_transforms`. Below the model (:mod:`optcal.model` reads URDF
origins with these), so every package may use them.
"""
from __future__ import annotations

import numpy as np


def np_rot(axis: str, angle) -> np.ndarray:
    """Rotation matrices about ``axis`` for an array of angles, shape ``angle.shape + (3, 3)``."""
    angle = np.asarray(angle, dtype=float)
    c, s = np.cos(angle), np.sin(angle)
    R = np.zeros(angle.shape + (3, 3))
    k = "xyz".index(axis)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    R[..., k, k] = 1.0
    R[..., i, i], R[..., i, j], R[..., j, i], R[..., j, j] = c, -s, s, c
    return R


def rpy_to_matrix(rpy) -> np.ndarray:
    """URDF roll-pitch-yaw to rotation matrix, ``(..., 3) -> (..., 3, 3)``."""
    rpy = np.asarray(rpy, dtype=float)
    return np_rot("z", rpy[..., 2]) @ np_rot("y", rpy[..., 1]) @ np_rot("x", rpy[..., 0])


def matrix_to_rpy(R) -> np.ndarray:
    """Inverse of :func:`rpy_to_matrix`, ``(..., 3, 3) -> (..., 3)``, accurate at gimbal lock too.

    ``yaw = atan2(R10, R00)``; then ``R' = Rz(yaw)^T R = Ry(pitch) Rx(roll)`` exactly, and
    ``pitch = atan2(-R'20, R'00)``, ``roll = atan2(-R'12, R'11)`` come from entries of size ~1,
    so ``rpy_to_matrix(matrix_to_rpy(R))`` reproduces ``R`` to round-off even near pitch = +-pi/2.
    """
    R = np.asarray(R, dtype=float)
    yaw = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    Rp = np.swapaxes(np_rot("z", yaw), -1, -2) @ R
    pitch = np.arctan2(-Rp[..., 2, 0], Rp[..., 0, 0])
    roll = np.arctan2(-Rp[..., 1, 2], Rp[..., 1, 1])
    return np.stack([roll, pitch, yaw], axis=-1)


def homogeneous(R, p) -> np.ndarray:
    """Stack rotations ``(..., 3, 3)`` and translations ``(..., 3)`` into ``(..., 4, 4)``."""
    R = np.asarray(R, dtype=float)
    T = np.zeros(R.shape[:-2] + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def link_matrix(convention: str, d, theta, a, alpha, beta=None) -> np.ndarray:
    """Numeric link transform, ``(4, 4)``: the numpy twin of :func:`optcal.kinematics.sx_transforms.sx_link`.

    Standard DH (paper eq. 4): ``Tz(d) Rz(theta) Tx(a) Rx(alpha) [Ry(beta)]``;
    MDH (Craig): ``Rx(alpha) Tx(a) [Ry(beta)] Rz(theta) Tz(d)``. ``theta`` (``d`` for a
    prismatic joint) includes the joint value.
    """
    if convention == "dh":
        R = np_rot("z", theta) @ np_rot("x", alpha)
        if beta is not None:
            R = R @ np_rot("y", beta)
        return homogeneous(R, [a * np.cos(theta), a * np.sin(theta), d])
    R1 = np_rot("x", alpha)
    if beta is not None:
        R1 = R1 @ np_rot("y", beta)
    Rz = np_rot("z", theta)
    return homogeneous(R1 @ Rz, np.array([a, 0.0, 0.0]) + R1 @ (Rz @ np.array([0.0, 0.0, d])))


def frame_matrix(xyz, rpy) -> np.ndarray:
    """``Trans(xyz) R(rpy)`` as ``(4, 4)``."""
    return homogeneous(rpy_to_matrix(rpy), xyz)


def rotvec_to_matrix(v) -> np.ndarray:
    """Rotation vector (axis times angle, radians) to rotation matrix, ``(..., 3) -> (..., 3, 3)``.

    Rodrigues' formula ``R = I + sin(t)/t K + (1 - cos t)/t^2 K^2`` with ``K = [v]x`` and
    ``t = |v|``; both coefficients as ``sinc`` terms, so small angles (and 0) are exact.
    """
    v = np.asarray(v, dtype=float)
    t = np.linalg.norm(v, axis=-1)[..., None, None]
    K = np.zeros(v.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return np.eye(3) + np.sinc(t / np.pi) * K + 0.5 * np.sinc(t / (2.0 * np.pi)) ** 2 * (K @ K)


def quaternion_to_matrix(wxyz) -> np.ndarray:
    """Unit quaternion ``(w, x, y, z)`` to rotation matrix, ``(..., 4) -> (..., 3, 3)`` (normalized first)."""
    qn = np.asarray(wxyz, dtype=float)
    w, x, y, z = np.moveaxis(qn / np.linalg.norm(qn, axis=-1, keepdims=True), -1, 0)
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def rotation_error(R_model, R_meas) -> np.ndarray:
    """Small-rotation residual in the end frame, ``vee(skew(R_meas^T R_model))``, shape ``(..., 3)``.

    Equals the rotation vector of ``R_meas^T R_model`` to first order (exactly
    ``sin(angle) * axis``); this is the orientation residual optcal's problems use.
    """
    M = np.swapaxes(R_meas, -1, -2) @ R_model
    return 0.5 * np.stack([M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0],
                           M[..., 1, 0] - M[..., 0, 1]], axis=-1)


def rotation_angle(R_a, R_b) -> np.ndarray:
    """Angle (rad) of ``R_a^T R_b``, robust near 0 and pi, shape ``(...)``."""
    M = np.swapaxes(R_a, -1, -2) @ R_b
    s = 0.5 * np.linalg.norm(np.stack([M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0],
                                       M[..., 1, 0] - M[..., 0, 1]], axis=-1), axis=-1)
    c = 0.5 * (np.trace(M, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(s, c)


def max_pose_difference(Ta: np.ndarray, Tb: np.ndarray) -> tuple[float, float]:
    """Largest position and rotation difference of two pose stacks.

    Parameters
    ----------
    Ta, Tb : ndarray, shape ``(M, 4, 4)``
        Same length unit.

    Returns
    -------
    max_position_diff : float
        Largest ``|p_a - p_b|``, the poses' length unit.
    max_rotation_diff : float
        Largest angle of ``R_a^T R_b``, radians.
    """
    dpos = np.linalg.norm(Ta[:, :3, 3] - Tb[:, :3, 3], axis=1)
    drot = rotation_angle(Ta[:, :3, :3], Tb[:, :3, :3])
    return float(dpos.max()), float(np.abs(drot).max())
