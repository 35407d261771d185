"""Forward kinematics of joint-origin (URDF) robots, once symbolic (CasADi) and once numpy.

Joint ``i`` (:class:`~optcal.model.urdf_robot.OriginJoint`) with kinematic values
``x, y, z, roll, pitch, yaw, offset`` contributes

    ``Trans(x, y, z) Rz(yaw) Ry(pitch) Rx(roll) M(u, q_i + offset)``

with ``M`` the rotation about (revolute) or translation along (prismatic) the unit axis ``u``
(Rodrigues: ``R = I + sin(t) K + (1 - cos(t)) K^2``, ``K = [u]x``). The base and tool frames
wrap the chain as for DH robots (:func:`optcal.kinematics.symbolic.symbolic_fk`).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..model.layout import kinematic_slices
from .transforms import sx_frame, sx_rot

N_FIELDS = 7


def _sx_axis_motion(axis, revolute: bool, t):
    """``M(u, t)`` as SX 4x4 (``axis`` numeric, ``t`` symbolic)."""
    u = [float(a) for a in axis]
    T = ca.SX.eye(4)
    if not revolute:
        T[0, 3], T[1, 3], T[2, 3] = u[0] * t, u[1] * t, u[2] * t
        return T
    for k, name in enumerate("xyz"):  # a coordinate axis (the usual case): the plain rotation
        if abs(u[k]) == 1.0 and sum(abs(v) for v in u) == 1.0:
            return sx_rot(name, u[k] * t)
    K = ca.DM([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    R = ca.DM.eye(3) + ca.sin(t) * K + (1 - ca.cos(t)) * (K @ K)
    T[:3, :3] = R
    return T


def sx_chain(robot, q, p):
    """``prod_i origin_i M_i`` (SX 4x4).

    Parameters
    ----------
    robot : Robot
        A joint-origin robot.
    q : SX, shape ``(n_joints,)``
    p : SX, shape ``(n_kin,)`` (joint blocks: :func:`~optcal.model.layout.kinematic_slices`)
    """
    T = None
    for i, (j, block) in enumerate(zip(robot.joints, kinematic_slices(robot).joints)):
        x, y, z, roll, pitch, yaw, offset = (p[block.start + m] for m in range(N_FIELDS))
        A = sx_frame(x, y, z, roll, pitch, yaw) @ _sx_axis_motion(j.axis, j.is_revolute, q[i] + offset)
        T = A if T is None else T @ A
    return T


def chain_joints(ch, robot, rows, Q) -> None:
    """Advance a :class:`optcal.kinematics.vectorized._Chain` through the joints (numpy twin of :func:`sx_chain`).

    Origin x, y, z translate along the current frame's axes, yaw, pitch, roll rotate about
    them (that order, as ``Rz Ry Rx``), then the joint (and its offset) moves about / along
    the joint axis.

    Parameters
    ----------
    rows : list of (int, ndarray)
        Kinematic-vector column of each joint's first field and its 7 values.
    Q : ndarray, shape ``(M, n_joints)``
    """
    for i, (j, (k, vals)) in enumerate(zip(robot.joints, rows)):
        for m in range(3):
            ch.translate(k + m, m, vals[m])
        ch.rotate(k + 5, 2, vals[5])
        ch.rotate(k + 4, 1, vals[4])
        ch.rotate(k + 3, 0, vals[3])
        amount = Q[:, i] + vals[6]
        if j.is_revolute:
            ch.rotate_axis(k + 6, np.asarray(j.axis, dtype=float), amount)
        else:
            ch.translate_axis(k + 6, np.asarray(j.axis, dtype=float), amount)
