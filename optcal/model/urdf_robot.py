"""Joint-origin robots: the URDF joint model as a second description behind :class:`Robot`.

A joint-origin robot is a :class:`~optcal.model.robot.Robot` with ``convention == 'urdf'``
whose joints are :class:`OriginJoint`: per moving joint ``i`` a fixed origin (translation
``xyz`` and URDF ``rpy``, from the previous joint's frame) followed by the joint motion about
(revolute) or along (prismatic) a unit ``axis``, with an optional joint ``offset`` added to q:

    ``T = Base * prod_i Trans(xyz_i) R(rpy_i) M_i(q_i + offset_i) * Tool``

(``R(rpy) = Rz(yaw) Ry(pitch) Rx(roll)``, ``M_i`` a rotation about / translation along
``axis_i``). Its kinematic vector is, per joint, ``x y z roll pitch yaw offset`` (7 values,
named ``<urdf joint name>.<field>``), then the base and tool frames as for DH robots
(:mod:`optcal.model.layout`). Everything downstream of the model layer sees a ``Robot``.

From a URDF (:func:`robot_from_urdf`): the chain ``base_link -> tip_link``; fixed joints are
folded into the next moving joint's origin, fixed joints after the last moving joint become the
tool frame; lengths in metres, angles in radians (URDF's units). Continuous joints are revolute
joints with limits ``[-2 pi, 2 pi]`` (``continuous=True`` is kept).

DH/MDH conversion (:func:`to_joint_origin`, :func:`to_dh`): standard DH
``A_i(q) = M_z(q) A_i(0)`` puts ``A_{i-1}(0)`` into the origin of joint ``i`` (identity for
joint 1) and ``A_N(0) Tool`` into the tool; MDH ``A_i(q) = A_i(0) M_z(q)`` puts ``A_i(0)`` into
the origin of joint ``i``. The way back is exact when every axis is ``z`` and every origin has
the DH (MDH) form; otherwise :func:`to_dh` raises, naming the joint.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ModelError
from ..transforms import frame_matrix, link_matrix, matrix_to_rpy
from ..lazy import lazy_module
from .robot import TERM_FIELDS, URDF, Frame, Joint, Robot, has_joint_terms  # noqa: F401 (has_joint_terms: also here)

if TYPE_CHECKING:
    from . import urdf_chain
else:  # the XML reader: loaded when a URDF file is read (not for a robot YAML file)
    urdf_chain = lazy_module("optcal.model.urdf_chain")

ORIGIN_FIELDS = ("x", "y", "z", "roll", "pitch", "yaw", "offset")
"""Kinematic fields of one joint-origin joint, in kinematic-vector order."""
CONTINUOUS_LIMITS = (-2 * math.pi, 2 * math.pi)
"""Joint range given to URDF continuous joints (for sampling and data checks), radians."""


@dataclass(frozen=True)
class OriginJoint:
    """One moving joint of a joint-origin robot.

    Attributes
    ----------
    name : str
        The URDF joint's name (parameter names are ``f"{name}.{field}"``).
    type : {'revolute', 'prismatic'}
    xyz : tuple of float
        Origin translation, length unit.
    rpy : tuple of float
        Origin rotation, URDF roll-pitch-yaw, radians.
    axis : tuple of float
        Unit joint axis in the frame after the origin.
    offset : float
        Added to q (radians or length unit).
    limits : tuple of float
        ``(lo, hi)`` of q in radians / length unit.
    continuous : bool
        A URDF continuous joint.
    compliance : float or None
        Joint compliance (rad/Nm) under the gravity torque; None: no such parameter.
    scale : float or None
        Joint scale error (angle = (1 + scale) q + offset); None: no such parameter.
    load : JointLoad or None
        The weight and centre of mass carried by the joint's segment (needed for compliance).
    coupling : float or None
        Coupling-matrix entry: the joint also moves by ``coupling x`` the command of joint
        ``coupled`` (a differential wrist); None: no such parameter.
    coupled : str or None
        The name of the joint whose command couples into this one.
    """

    name: str
    type: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    offset: float
    limits: tuple[float, float]
    continuous: bool = False
    compliance: float | None = None
    scale: float | None = None
    load: "JointLoad | None" = None
    coupling: float | None = None
    coupled: str | None = None

    @property
    def is_revolute(self) -> bool:
        return self.type == "revolute"

    @property
    def has_terms(self) -> bool:
        """True when the joint carries a compliance, scale or coupling parameter."""
        return self.compliance is not None or self.scale is not None or self.coupling is not None

    def field_names(self) -> tuple[str, ...]:
        return ORIGIN_FIELDS + tuple(f for f in TERM_FIELDS if getattr(self, f) is not None)

    def values(self) -> tuple[float, ...]:
        return (tuple(self.xyz) + tuple(self.rpy) + (self.offset,)
                + tuple(float(getattr(self, f)) for f in TERM_FIELDS if getattr(self, f) is not None))

    def parameter_name(self, field: str, index: int) -> str:
        return f"{self.name}.{field}"

    def angle_fields(self) -> frozenset:
        return frozenset(("roll", "pitch", "yaw", "offset") if self.is_revolute else ("roll", "pitch", "yaw"))

    def offset_field(self) -> str:
        return "offset"

    def with_values(self, vals) -> "OriginJoint":
        v = [float(x) for x in vals]
        terms = dict(zip((f for f in TERM_FIELDS if getattr(self, f) is not None), v[7:]))
        return OriginJoint(self.name, self.type, tuple(v[:3]), tuple(v[3:6]), self.axis, v[6], self.limits,
                           self.continuous, terms.get("compliance"), terms.get("scale"), self.load,
                           terms.get("coupling"), self.coupled)

    def reach(self) -> float:
        return math.hypot(*self.xyz)

    def origin_matrix(self) -> np.ndarray:
        """``Trans(xyz) R(rpy)``, ``(4, 4)``."""
        return frame_matrix(self.xyz, self.rpy)


@dataclass(frozen=True)
class JointLoad:
    """What gravity pulls on in one joint's segment (the links moved by the joint and by no later
    chain joint, fixed children and a payload included).

    Attributes
    ----------
    weight : tuple of float
        ``m g`` of the segment in the chain's root frame, shape ``(3,)``, newtons.
    com : tuple of float
        Centre of mass of the segment in the joint's child frame (after the joint motion),
        shape ``(3,)``, length unit.
    """

    weight: tuple[float, float, float]
    com: tuple[float, float, float]


def is_joint_origin(robot: Robot) -> bool:
    """True for a joint-origin (URDF) robot."""
    return robot.convention == URDF


# ---- from a URDF chain ----------------------------------------------------------------------

def xyz_rpy_of(T: np.ndarray) -> tuple[tuple, tuple]:
    """``(xyz, rpy)`` tuples of a homogeneous transform ``(4, 4)`` (URDF rpy)."""
    return tuple(float(v) + 0.0 for v in T[:3, 3]), tuple(float(v) + 0.0 for v in matrix_to_rpy(T[:3, :3]))


def _folded(joints) -> tuple[tuple, tuple]:
    """``(xyz, rpy)`` of the product of the origins of ``joints`` (one joint: its own numbers, exactly)."""
    if len(joints) == 1:
        return joints[0].xyz, joints[0].rpy
    T = joints[0].origin
    for j in joints[1:]:
        T = T @ j.origin
    return xyz_rpy_of(T)


def robot_from_chain(chain, name: str) -> Robot:
    """The joint-origin robot of a :class:`~optcal.model.urdf_chain.UrdfChain` (metres, radians).

    Raises
    ------
    ModelError
        A chain without a moving joint, or more than 64 moving joints.
    """
    joints, run = [], []  # run: the fixed joints since the last moving joint
    for j in chain.joints:
        if j.type == "fixed":
            run.append(j)
            continue
        xyz, rpy = _folded(run + [j])
        run = []
        continuous = j.type == "continuous"
        limits = CONTINUOUS_LIMITS if continuous or j.limits is None else j.limits
        joints.append(OriginJoint(j.name, "prismatic" if j.type == "prismatic" else "revolute", tuple(xyz),
                                  tuple(rpy), tuple(float(a) for a in j.axis), 0.0, tuple(limits), continuous))
    if not joints:
        raise ModelError(f"URDF file '{chain.path}': the chain '{chain.base_link}' -> '{chain.tip_link}' has no "
                         f"revolute, continuous or prismatic joint")
    if len(joints) > 64:
        raise ModelError(f"URDF file '{chain.path}': {len(joints)} moving joints on the chain (at most 64)")
    tool = Frame(*_folded(run)) if run else None
    return Robot(name, URDF, "m", "rad", tuple(joints), None, tool, str(chain.path),
                 (chain.base_link, chain.tip_link))


def parse_chain_option(text: str | None) -> tuple[str | None, str | None]:
    """``'BASE:TIP'`` -> ``(base, tip)``; either side may be empty (default); None -> defaults.

    Raises
    ------
    ModelError
    """
    if text is None:
        return None, None
    if text.count(":") != 1:
        raise ModelError(f"option --chain: expected BASE_LINK:TIP_LINK, got {text!r}")
    base, tip = (part.strip() or None for part in text.split(":"))
    return base, tip


def robot_from_urdf(path, chain: str | tuple | None = None) -> Robot:
    """Read a URDF file as a joint-origin robot.

    Parameters
    ----------
    path : str or Path
    chain : str or (str, str), optional
        ``'BASE_LINK:TIP_LINK'`` (default: the root link and the single leaf below it).

    Raises
    ------
    DataError, ModelError
        One line naming the file and the joint / field.
    """
    base, tip = parse_chain_option(chain) if isinstance(chain, str) or chain is None else chain
    ch = urdf_chain.read_urdf_chain(path, base, tip, strict=True)
    return robot_from_chain(ch, ch.robot_name or "urdf")


# ---- DH / MDH <-> joint origins ----------------------------------------------------------------

def to_joint_origin(robot: Robot) -> Robot:
    """The joint-origin form of a DH or MDH robot (same forward kinematics, same units).

    Joints are named ``joint_1 .. joint_N``; offsets are 0; every axis is ``z``.
    """
    if is_joint_origin(robot):
        return robot
    links = [link_matrix(robot.convention, j.d, j.theta, j.a, j.alpha, j.beta) for j in robot.joints]
    if robot.convention == "dh":
        origins = [np.eye(4)] + links[:-1]
        tail = links[-1]
    else:
        origins = links
        tail = np.eye(4)
    if robot.tool is not None:
        tail = tail @ frame_matrix(robot.tool.xyz, robot.tool.rpy)
    joints = []
    for i, (j, O) in enumerate(zip(robot.joints, origins), start=1):
        xyz, rpy = xyz_rpy_of(O)
        joints.append(OriginJoint(f"joint_{i}", j.type, xyz, rpy, (0.0, 0.0, 1.0), 0.0, j.limits))
    tool = None if np.array_equal(tail, np.eye(4)) else Frame(*xyz_rpy_of(tail))
    return Robot(robot.name, URDF, robot.length_unit, robot.angle_unit, tuple(joints), robot.base, tool,
                 robot.source)


def _dh_values(T: np.ndarray, convention: str, tol: float, where: str):
    """``(d, theta, a, alpha)`` with ``link_matrix(convention, ...) == T``, else ModelError."""
    R, p = T[:3, :3], T[:3, 3]
    if convention == "dh":  # R = Rz(theta) Rx(alpha), p = (a cos theta, a sin theta, d)
        theta, alpha = math.atan2(R[1, 0], R[0, 0]), math.atan2(R[2, 1], R[2, 2])
        d, a = p[2], p[0] * math.cos(theta) + p[1] * math.sin(theta)
    else:  # R = Rx(alpha) Rz(theta), p = (a, -sin(alpha) d, cos(alpha) d)
        alpha, theta = math.atan2(-R[1, 2], R[2, 2]), math.atan2(-R[0, 1], R[0, 0])
        a, d = p[0], -math.sin(alpha) * p[1] + math.cos(alpha) * p[2]
    vals = tuple(float(v) + 0.0 for v in (d, theta, a, alpha))
    if not np.allclose(link_matrix(convention, *vals), T, rtol=0.0, atol=tol):
        raise ModelError(f"{where}: the origin is not one {convention.upper()} link transform (Tz(d) Rz(theta) "
                         f"Tx(a) Rx(alpha) for DH, Rx(alpha) Tx(a) Rz(theta) Tz(d) for MDH); keep the joint-origin form")
    return vals


def _named(robot: Robot) -> str:
    return f"robot file '{robot.source}'" if robot.source else f"robot '{robot.name}'"


def to_dh(robot: Robot, convention: str = "dh", tol: float = 1e-12) -> Robot:
    """The DH (or MDH) form of a joint-origin robot, where exact (same forward kinematics).

    Joint offsets go into ``theta`` (``d`` for prismatic joints); the first origin (DH) or the
    trailing tool (MDH) is kept as the base / tool frame. ``tol``: largest entry difference of an
    origin and its DH form (length unit for translations), e.g. for URDFs written with rounded
    numbers (UR's ``1.570796327``).

    Raises
    ------
    ModelError
        A joint axis other than ``+z``, or an origin without the DH / MDH form.
    """
    if not is_joint_origin(robot):
        return robot
    if convention not in ("dh", "mdh"):
        raise ModelError(f"convention {convention!r}: expected dh or mdh")
    for i, j in enumerate(robot.joints, start=1):
        if tuple(j.axis) != (0.0, 0.0, 1.0):
            raise ModelError(f"{_named(robot)}, joint {i} ('{j.name}'), field 'axis': {j.axis} is not z; "
                             f"no exact {convention.upper()} form")
    origins = [j.origin_matrix() for j in robot.joints]
    tool = robot.tool
    base = robot.base
    if convention == "dh":
        if not np.array_equal(origins[0], np.eye(4)):
            B = origins[0] if base is None else frame_matrix(base.xyz, base.rpy) @ origins[0]
            base = Frame(*xyz_rpy_of(B))
        tail = np.eye(4) if tool is None else frame_matrix(tool.xyz, tool.rpy)
        shapes = origins[1:] + [tail]
        try:
            last = _dh_values(tail, "dh", tol, "tool")
            tool = None
        except ModelError:
            last = (0.0, 0.0, 0.0, 0.0)
        rows = [_dh_values(O, "dh", tol, f"{_named(robot)}, joint {i + 2} ('{robot.joints[i + 1].name}')")
                for i, O in enumerate(shapes[:-1])] + [last]
    else:
        rows = [_dh_values(O, "mdh", tol, f"{_named(robot)}, joint {i + 1} ('{j.name}')")
                for i, (j, O) in enumerate(zip(robot.joints, origins))]
    joints = []
    for k, (j, (d, theta, a, alpha)) in enumerate(zip(robot.joints, rows)):
        if j.is_revolute:
            theta += j.offset
        else:
            d += j.offset
        joints.append(Joint(j.type, d, theta, a, alpha, None, j.limits))
    return Robot(robot.name, convention, robot.length_unit, robot.angle_unit, tuple(joints), base, tool,
                 robot.source)
