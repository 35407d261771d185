"""Symbolic (CasADi) forward kinematics of joint-origin (URDF) robots.

Joint ``i`` (:class:`~optcal.model.urdf_robot.OriginJoint`) with kinematic values
``x, y, z, roll, pitch, yaw, offset`` contributes

    ``Trans(x, y, z) Rz(yaw) Ry(pitch) Rx(roll) M(u, q_i + offset)``

with ``M`` the rotation about (revolute) or translation along (prismatic) the unit axis ``u``
(Rodrigues: ``R = I + sin(t) K + (1 - cos(t)) K^2``, ``K = [u]x``). The base and tool frames
wrap the chain as for DH robots (:func:`optcal.kinematics.symbolic.symbolic_fk`). The numpy
twin is :func:`optcal.kinematics.vectorized.chain_joints`.
"""
from __future__ import annotations

import casadi as ca

from ..model.layout import kinematic_slices
from .sx_transforms import sx_frame, sx_rot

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
