"""Frozen description of a serial robot (the *model* side of the model/data split).

Internal units: lengths stay in the robot file's length unit (mm or m); angles are radians.
Conversion back to the file's units happens only when writing or reporting
(:meth:`Robot.angle_to_file`).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

LENGTH_UNITS = ("mm", "m")
ANGLE_UNITS = ("deg", "rad")
CONVENTIONS = ("dh", "mdh")
URDF = "urdf"
"""Convention of a joint-origin robot (URDF joint model, :mod:`optcal.model.urdf_robot`)."""
JOINT_TYPES = ("revolute", "prismatic")
TERM_FIELDS = ("compliance", "scale", "coupling")
"""Optional joint-term fields of a joint-origin joint after its origin fields (present = parameter
exists; see :mod:`optcal.kinematics.joint_terms`); here, not in the URDF reader, for start-up."""
STANDARD_GRAVITY = (0.0, 0.0, -9.81)
"""Gravity in the chain's root frame, m/s^2 (pinocchio's default; :mod:`optcal.model.urdf_inertia`)."""
DH_FIELDS = ("d", "theta", "a", "alpha", "beta")
FRAME_FIELDS = ("x", "y", "z", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class Joint:
    """One row of the DH (or MDH) table.

    Attributes
    ----------
    type : {'revolute', 'prismatic'}
    d, a : float
        Lengths in the robot's length unit. For a prismatic joint ``d`` is the offset added to q.
    theta, alpha : float
        Angles in radians. For a revolute joint ``theta`` is the offset added to q.
    beta : float or None
        Hayati rotation about y (radians); ``None`` means the parameter does not exist.
    limits : tuple of float
        ``(lo, hi)`` in radians (revolute) or the length unit (prismatic).
    """

    type: str
    d: float
    theta: float
    a: float
    alpha: float
    beta: float | None
    limits: tuple[float, float]

    @property
    def is_revolute(self) -> bool:
        return self.type == "revolute"

    def field_names(self) -> tuple[str, ...]:
        """Names of this joint's kinematic parameters, in docs/spec.md order."""
        return DH_FIELDS if self.beta is not None else DH_FIELDS[:4]

    def values(self) -> tuple[float, ...]:
        """Values matching :meth:`field_names` (internal units)."""
        vals = (self.d, self.theta, self.a, self.alpha)
        return vals + ((self.beta,) if self.beta is not None else ())

    # ---- the joint-description interface shared with urdf_robot.OriginJoint ------------
    def parameter_name(self, field: str, index: int) -> str:
        """docs/spec.md section 2 name of ``field`` of this joint, 1-based ``index``: ``'theta3'``."""
        return f"{field}{index}"

    def angle_fields(self) -> frozenset:
        """Fields of this joint that are angles."""
        return frozenset(("theta", "alpha", "beta"))

    def offset_field(self) -> str:
        """The field added to the joint value q (the joint offset)."""
        return "theta" if self.is_revolute else "d"

    def with_values(self, vals) -> "Joint":
        """A copy with the values of :meth:`field_names` replaced (internal units)."""
        beta = float(vals[4]) if self.beta is not None else None
        return Joint(self.type, float(vals[0]), float(vals[1]), float(vals[2]), float(vals[3]), beta, self.limits)

    def reach(self) -> float:
        """Length this link adds to the arm (``sqrt(a^2 + d^2)``), length unit."""
        return math.hypot(self.a, self.d)


@dataclass(frozen=True)
class Frame:
    """A fixed frame: translation ``xyz`` (length unit) then URDF rpy (radians).

    ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (fixed-axis roll-pitch-yaw).
    """

    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def values(self) -> tuple[float, ...]:
        """``(x, y, z, roll, pitch, yaw)``."""
        return tuple(self.xyz) + tuple(self.rpy)


IDENTITY_FRAME = Frame()


@dataclass(frozen=True)
class Robot:
    """A serial robot read from a robot file (docs/spec.md section 1).

    Attributes
    ----------
    name : str
    convention : {'dh', 'mdh', 'urdf'}
        'urdf': joint-origin description (joints are :class:`~optcal.model.urdf_robot.OriginJoint`).
    length_unit : {'mm', 'm'}
    angle_unit : {'deg', 'rad'}
    joints : tuple of Joint
        Base to tip.
    base, tool : Frame or None
        Optional fixed frames before joint 1 and after the last joint.
    source : str or None
        The file the robot was read from (for messages).
    """

    name: str
    convention: str
    length_unit: str
    angle_unit: str
    joints: tuple[Joint, ...]
    base: Frame | None = None
    tool: Frame | None = None
    source: str | None = field(default=None, compare=False)
    chain: tuple[str, str] | None = field(default=None, compare=False)
    """``(base_link, tip_link)`` of the URDF chain a joint-origin robot came from, else None."""

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def angle_factor(self) -> float:
        """File angle unit per radian (``180/pi`` for 'deg', 1 for 'rad')."""
        return 180.0 / math.pi if self.angle_unit == "deg" else 1.0

    @property
    def meters_per_length_unit(self) -> float:
        return 1e-3 if self.length_unit == "mm" else 1.0

    def joint_limits(self):
        """Joint limits in internal units, shape ``(n_joints, 2)``."""
        return np.array([j.limits for j in self.joints], dtype=float)

    def joint_factor(self, i: int) -> float:
        """File units per internal unit for joint ``i`` (0-based) values q_i."""
        return self.angle_factor if self.joints[i].is_revolute else 1.0

    def characteristic_length(self) -> float:
        """Length scale L of the arm, in its length unit.

        The sum over joints of ``sqrt(a^2 + d^2)`` (the origin offset for a joint-origin robot),
        plus the stroke ``max(|lo|, |hi|)`` of each
        prismatic joint, plus the base/tool offsets. Used to make angle and length Jacobian
        columns comparable (an angle error of 1 rad moves a point at distance L by L). A chain
        with no length at all (a pure rotation stack) gets 1 m.
        """
        total = sum(j.reach() for j in self.joints)
        total += sum(max(abs(j.limits[0]), abs(j.limits[1])) for j in self.joints if not j.is_revolute)
        for frame in (self.base, self.tool):
            if frame is not None:
                total += math.hypot(*frame.xyz)
        one_metre = 1.0 / self.meters_per_length_unit
        return total if total > 1e-6 * one_metre else one_metre

    def replace(self, **changes) -> "Robot":
        """A copy with some fields changed (dataclasses.replace)."""
        import dataclasses

        return dataclasses.replace(self, **changes)

    def with_limit_margin(self, margin: float) -> "Robot":
        """A copy with every joint range widened by ``margin`` (the robot's angle / length unit), for
        data recorded slightly beyond a description's (soft) limits; ``self`` when ``margin`` is 0."""
        if margin == 0.0:
            return self
        joints = tuple(dataclasses.replace(j, limits=(j.limits[0] - margin / self.joint_factor(i),
                                                     j.limits[1] + margin / self.joint_factor(i)))
                       for i, j in enumerate(self.joints))
        return self.replace(joints=joints)


def has_joint_terms(robot: Robot) -> bool:
    """True for a joint-origin robot with a compliance, scale or coupling parameter on some joint."""
    return robot.convention == URDF and any(j.has_terms for j in robot.joints)
