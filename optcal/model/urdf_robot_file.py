"""optcal's own file form of a joint-origin robot (``convention: urdf``), read and written.

```yaml
name: ur10e
convention: urdf                 # joint origins (docs/urdf.md)
units: {length: m, angle: rad}
chain: [base_link, wrist_3_link] # optional: the URDF chain it came from (for export-urdf --into)
joints:
  - name: shoulder_pan_joint     # the URDF joint's name (parameter names: shoulder_pan_joint.x ...)
    type: revolute               # revolute | prismatic
    xyz: [0, 0, 0.1807]          # origin, length unit
    rpy: [0, 0, 0]               # origin, URDF roll-pitch-yaw, angle unit
    axis: [0, 0, 1]              # joint axis (normalised when read)
    offset: 0                    # optional: added to q (angle unit / length unit)
    limits: [-6.283185307179586, 6.283185307179586]
    continuous: false            # optional: a URDF continuous joint
base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}   # optional, as for DH files
tool: {xyz: [0, 0, 0], rpy: [0, 0, 0]}   # optional
```

Validation follows the DH robot files (:mod:`optcal.model.robot_file`): one-line messages
naming the file, the joint (1-based) and the field.
"""
from __future__ import annotations

import math

from ..errors import ModelError, where
from .robot import URDF, Robot
from .urdf_robot import OriginJoint

KIND = "robot file"
TOP_KEYS = ("name", "convention", "units", "chain", "joints", "base", "tool")
JOINT_KEYS = ("name", "type", "xyz", "rpy", "axis", "offset", "limits", "continuous")


def parse_origin_joints(joints, path, angle: float) -> tuple[OriginJoint, ...]:
    """The ``joints`` list of a ``convention: urdf`` file (``angle``: radians per file angle unit)."""
    from .robot_file import _check_keys as check_keys, _vector3 as vector3, number, parse_limits

    out, seen = [], set()
    for i, data in enumerate(joints, start=1):
        loc = where(KIND, path, joint=i)
        if not isinstance(data, dict):
            raise ModelError(f"{loc}: expected a mapping of joint fields, got {data!r}")
        check_keys(data, JOINT_KEYS, loc)
        for key in ("name", "type", "xyz", "rpy", "axis", "limits"):
            if key not in data:
                raise ModelError(f"{where(KIND, path, joint=i, field=key)}: missing")
        name = data["name"]
        if not isinstance(name, str) or not name.strip() or any(c.isspace() for c in name):
            raise ModelError(f"{where(KIND, path, joint=i, field='name')}: expected a joint name without "
                             f"spaces, got {name!r}")
        if name in seen:
            raise ModelError(f"{where(KIND, path, joint=i, field='name')}: joint name {name!r} is used twice")
        seen.add(name)
        jtype = data["type"]
        if jtype not in ("revolute", "prismatic"):
            raise ModelError(f"{where(KIND, path, joint=i, field='type')}: expected revolute or prismatic, "
                             f"got {jtype!r}")
        xyz = vector3(data["xyz"], where(KIND, path, joint=i, field="xyz"))
        rpy = tuple(v * angle for v in vector3(data["rpy"], where(KIND, path, joint=i, field="rpy")))
        axis = vector3(data["axis"], where(KIND, path, joint=i, field="axis"))
        norm = math.sqrt(sum(a * a for a in axis))
        if norm == 0.0:
            raise ModelError(f"{where(KIND, path, joint=i, field='axis')}: zero axis")
        factor = angle if jtype == "revolute" else 1.0
        offset = number(data.get("offset", 0), where(KIND, path, joint=i, field="offset")) * factor
        lo, hi = parse_limits(data["limits"], where(KIND, path, joint=i, field="limits"))
        continuous = data.get("continuous", False)
        if not isinstance(continuous, bool):
            raise ModelError(f"{where(KIND, path, joint=i, field='continuous')}: expected true or false, "
                             f"got {continuous!r}")
        unit_axis = tuple(a / norm for a in axis) if norm != 1.0 else tuple(axis)
        out.append(OriginJoint(name, jtype, xyz, rpy, unit_axis, offset, (lo * factor, hi * factor), continuous))
    return tuple(out)


def parse_chain(value, path) -> tuple[str, str] | None:
    """The optional ``chain: [base_link, tip_link]``."""
    if value is None:
        return None
    if (not isinstance(value, (list, tuple)) or len(value) != 2
            or not all(isinstance(v, str) and v.strip() for v in value)):
        raise ModelError(f"{where(KIND, path, field='chain')}: expected [base_link, tip_link], got {value!r}")
    return (value[0].strip(), value[1].strip())


def origin_robot_to_dict(robot: Robot, file_number) -> dict:
    """The ``convention: urdf`` document of a joint-origin robot (file units)."""
    angle = math.pi / 180.0 if robot.angle_unit == "deg" else 1.0
    joints = []
    for j in robot.joints:
        jf = angle if j.is_revolute else 1.0
        row = {"name": j.name, "type": j.type, "xyz": [float(v) for v in j.xyz],
               "rpy": [file_number(v, angle) for v in j.rpy], "axis": [float(v) for v in j.axis]}
        if j.offset != 0.0:
            row["offset"] = file_number(j.offset, jf)
        row["limits"] = [file_number(j.limits[0], jf), file_number(j.limits[1], jf)]
        if j.continuous:
            row["continuous"] = True
        joints.append(row)
    doc = {"name": robot.name, "convention": URDF,
           "units": {"length": robot.length_unit, "angle": robot.angle_unit}}
    if robot.chain is not None:
        doc["chain"] = list(robot.chain)
    doc["joints"] = joints
    return doc
