"""Read and write robot files (docs/spec.md section 1) with strict validation.

Files are parsed by optcal's one safe YAML loader (:mod:`optcal.io_yaml`: YAML 1.2 numbers,
no Python objects, duplicated keys and alias bombs refused). Every message names the file, the joint (1-based) and the field.
"""
from __future__ import annotations

import math
import os
import warnings
from typing import TYPE_CHECKING

import numpy as np

from .. import checks
from ..checks import MAX_ABS as CHECK_MAX_ABS, Checks, join
from ..errors import ModelError, OptcalWarning, where
from ..io_atomic import write_text_atomic
from ..io_read import read_text
from ..io_yaml import reads_as_string, safe_load_yaml, yaml  # its yaml: imported after a start-up seed
from ..lazy import lazy_module
from .robot import ANGLE_UNITS, CONVENTIONS, JOINT_TYPES, LENGTH_UNITS, URDF, Frame, Joint, Robot

if TYPE_CHECKING:
    from . import urdf_robot, urdf_robot_file as urdf_file, urdf_terms
else:  # the URDF (XML) side: loaded for joint-origin robots only (start-up of DH robots' commands)
    urdf_robot, urdf_terms = lazy_module("optcal.model.urdf_robot"), lazy_module("optcal.model.urdf_terms")
    urdf_file = lazy_module("optcal.model.urdf_robot_file")

KIND = "robot file"
TOP_KEYS = ("name", "convention", "units", "joints", "base", "tool")
URDF_SUFFIXES = (".urdf", ".xml")
JOINT_KEYS = ("type", "d", "theta", "a", "alpha", "beta", "limits")
FRAME_KEYS = ("xyz", "rpy")
MAX_JOINTS = 64
MAX_REACH_M = 100.0
"""Largest sum of the link lengths ``|d| + |a|`` and the base/tool offsets, in metres. No serial
arm or gantry reaches that far; a file declared in m beyond it most likely holds mm values."""
_DEG = math.pi / 180.0


MAX_ABS = CHECK_MAX_ABS  # no robot dimension, angle or limit in a file is larger than this (in its units)


def number(value, loc: str, *, err=ModelError, max_abs: float = MAX_ABS) -> float:
    """A finite real number of magnitude <= ``max_abs``, or a one-line error naming ``loc``
    (:func:`optcal.checks.number`; exponent literals such as ``1e-3`` accepted)."""
    return checks.number(value, loc, err, max_abs=max_abs)


def _frame(data, c: Checks, name, angle):
    c.mapping(data, name, FRAME_KEYS, what="a mapping with xyz and rpy")
    xyz = c.numbers(data.get("xyz", [0, 0, 0]), f"{name}.xyz")
    rpy = c.numbers(data.get("rpy", [0, 0, 0]), f"{name}.rpy")
    return Frame(xyz, tuple(v * angle for v in rpy))


def required(c: Checks, data: dict, keys, hints=None, prefix=None) -> None:
    """ModelError naming the first of ``keys`` missing from ``data`` (field ``prefix.key``, with
    its hint from ``hints``, if any)."""
    for key in keys:
        if key not in data:
            hint = (hints or {}).get(key)
            c.fail(join(prefix, key), f"missing ({hint})" if hint else "missing")


def _joint(data, c: Checks, angle, angle_unit):
    c.mapping(data, None, JOINT_KEYS, what="a mapping of joint fields")
    required(c, data, ("type", "d", "theta", "a", "alpha", "limits"),
             {"type": "revolute or prismatic", "limits": "[lo, hi]"})
    jtype = c.choice(data["type"], "type", JOINT_TYPES)
    vals = {key: c.number(data[key], key) for key in ("d", "theta", "a", "alpha")}
    beta = c.number(data["beta"], "beta") * angle if "beta" in data else None
    lo, hi = c.interval(data["limits"], "limits")
    factor = angle if jtype == "revolute" else 1.0
    for key in ("theta", "alpha"):
        if angle_unit == "rad" and abs(vals[key]) > 2 * math.pi:
            warnings.warn(f"{c.loc(key)}: |{vals[key]:g}| > 2*pi in a 'rad' file; is the unit really rad?",
                          OptcalWarning, stacklevel=3)
    return Joint(jtype, vals["d"], vals["theta"] * angle, vals["a"], vals["alpha"] * angle, beta,
                 (lo * factor, hi * factor))


def parse_robot(data, path="<robot>") -> Robot:
    """Validate a parsed robot document and build a :class:`Robot`.

    Raises
    ------
    ModelError
        With a one-line message naming the file, joint and field.
    """
    c = Checks(KIND, path, ModelError)
    if not isinstance(data, dict):
        c.fail(None, f"expected a mapping at the top level, got {type(data).__name__}")
    conv = data.get("convention")
    c.mapping(data, None, urdf_file.TOP_KEYS if conv == URDF else TOP_KEYS)
    required(c, data, ("name", "convention", "units", "joints"))
    name = c.string(data["name"], "name")
    conv = c.choice(data["convention"], "convention", CONVENTIONS + (URDF,))
    units = c.mapping(data["units"], "units", ("length", "angle"), what="{length: mm|m, angle: deg|rad}")
    allowed_units = {"length": tuple(LENGTH_UNITS), "angle": tuple(ANGLE_UNITS)}
    required(c, units, allowed_units, {k: " or ".join(v) for k, v in allowed_units.items()}, prefix="units")
    for key, allowed in allowed_units.items():
        c.choice(units[key], f"units.{key}", allowed)
    angle = _DEG if units["angle"] == "deg" else 1.0
    joints = c.items(data["joints"], "joints", maximum=MAX_JOINTS, what="joints")
    if conv == URDF:
        parsed = urdf_file.parse_origin_joints(joints, path, angle)
    else:
        parsed = tuple(_joint(j, c.at(joint=i), angle, units["angle"]) for i, j in enumerate(joints, start=1))
    base = _frame(data["base"], c, "base", angle) if data.get("base") is not None else None
    tool = _frame(data["tool"], c, "tool", angle) if data.get("tool") is not None else None
    _check_reach(parsed, base, tool, units["length"], path)
    chain = urdf_file.parse_chain(data.get("chain"), path) if conv == URDF else None
    return Robot(name, conv, units["length"], units["angle"], parsed, base, tool, str(path), chain)


def _check_reach(joints, base, tool, length_unit, path) -> None:
    """ModelError when the arm is longer than :data:`MAX_REACH_M` (mm values in an m file)."""
    reach = sum(j.reach() for j in joints)
    reach += sum(math.hypot(*f.xyz) for f in (base, tool) if f is not None)
    limit = MAX_REACH_M * (1000.0 if length_unit == "mm" else 1.0)
    if reach > limit:
        hint = "are the values in mm?" if length_unit == "m" else f"{MAX_REACH_M:g} m, is the unit right?"
        raise ModelError(f"{where(KIND, path, field='units.length')}: the link lengths add up to "
                         f"{reach:.6g} {length_unit}, more than {limit:g} {length_unit}; {hint}")


def is_urdf_path(path) -> bool:
    """True when ``path`` names a URDF (``.urdf`` / ``.xml``) rather than a robot YAML file."""
    return str(path).lower().endswith(URDF_SUFFIXES)


CSV_SUFFIXES = (".csv", ".tsv")


def looks_like_csv(path) -> bool:
    """Whether ``path`` is a table rather than a robot file: a ``.csv`` / ``.tsv`` name, or a
    first line of three or more comma-, semicolon- or tab-separated cells and no YAML ``key:``."""
    if str(path).lower().endswith(CSV_SUFFIXES):
        return True
    if not os.path.isfile(path):   # a FIFO or device is never opened here (the reader refuses it)
        return False
    try:
        with open(path, "rb") as f:
            first = f.readline(4096).decode("utf-8", "replace").strip()
    except OSError:
        return False   # the reader names the file that cannot be read
    if not first or first.startswith(("#", "<", "%", "---")) or ":" in first:
        return False
    return any(len(first.split(sep)) >= 3 for sep in (",", ";", "\t"))


def load_robot(path, chain=None) -> Robot:
    """Read and validate a robot file: robot YAML (DH, MDH or joint-origin) or a URDF.

    Parameters
    ----------
    path : str or Path
    chain : str or (str, str), optional
        URDF only: ``'BASE_LINK:TIP_LINK'`` (default: the root link to the single leaf).

    Returns
    -------
    Robot

    Raises
    ------
    ModelError, DataError
        One line naming the file and the joint / field.
    """
    if str(path).lower().endswith(".xacro"):
        raise ModelError(f"{where(KIND, path)}: a xacro file; expand it first (xacro {path} > robot.urdf)")
    if looks_like_csv(path):
        raise ModelError(f"{where(KIND, path)}: looks like a measurement CSV, not a robot file; are the "
                         f"arguments swapped? (the robot file comes first, then the CSV)")
    if is_urdf_path(path):
        # with the joint terms optcal wrote into it, if any (optcal.model.urdf_terms)
        return urdf_terms.read_terms(read_text(path, "URDF file"), urdf_robot.robot_from_urdf(path, chain), path)
    if chain is not None:
        raise ModelError(f"{checks.option('--chain')}: only for URDF robots, and '{path}' is a robot YAML file")
    return parse_robot(safe_load_yaml(path, KIND), path)


# ---- writing ----------------------------------------------------------------------------

def _file_number(internal: float, factor: float) -> float:
    """The file-unit value that reads back to exactly ``internal`` (``x * factor == internal``)."""
    if factor == 1.0:
        return float(internal)
    guess = internal / factor
    cands = [float(guess), float(np.nextafter(guess, np.inf)), float(np.nextafter(guess, -np.inf))]
    cands += [round(guess, k) for k in range(0, 16)]
    exact = [c for c in cands if c * factor == internal]
    return min(exact, key=lambda c: len(repr(c))) if exact else float(guess)


def robot_to_dict(robot: Robot, comment_free: bool = True) -> dict:
    """The robot file document of ``robot`` (file units; reads back to an equal Robot)."""
    angle = _DEG if robot.angle_unit == "deg" else 1.0
    doc = urdf_file.origin_robot_to_dict(robot, _file_number) if robot.convention == URDF else None
    if doc is not None:
        return _with_frames(doc, robot, angle)
    joints = []
    for j in robot.joints:
        jf = angle if j.is_revolute else 1.0
        row = {"type": j.type, "d": float(j.d), "theta": _file_number(j.theta, angle), "a": float(j.a),
               "alpha": _file_number(j.alpha, angle)}
        if j.beta is not None:
            row["beta"] = _file_number(j.beta, angle)
        row["limits"] = [_file_number(j.limits[0], jf), _file_number(j.limits[1], jf)]
        joints.append(row)
    doc = {"name": robot.name, "convention": robot.convention,
           "units": {"length": robot.length_unit, "angle": robot.angle_unit}, "joints": joints}
    return _with_frames(doc, robot, angle)


def _with_frames(doc: dict, robot: Robot, angle: float) -> dict:
    for key, frame in (("base", robot.base), ("tool", robot.tool)):
        if frame is not None:
            doc[key] = {"xyz": [float(v) for v in frame.xyz],
                        "rpy": [_file_number(v, angle) for v in frame.rpy]}
    return doc


class _FlowListDumper(getattr(yaml, "CSafeDumper", yaml.SafeDumper)):
    """Robot files: numeric lists in flow style, floats as ``repr``, YAML-1.2-ambiguous strings quoted;
    libyaml's emitter when PyYAML has it (the same text as PyYAML's own, a test checks; 4x faster)."""


def _represent_list(dumper, data):
    flow = all(isinstance(v, (int, float)) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


def _represent_float(dumper, value):
    return dumper.represent_scalar("tag:yaml.org,2002:float", repr(float(value)))


def _represent_str(dumper, value):
    """A string optcal's loader would read as a number, boolean or null (``1e3``, YAML 1.2) is
    quoted; PyYAML's YAML 1.1 resolvers would write it plain."""
    style = None if reads_as_string(value) else "'"
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=style)


_FlowListDumper.add_representer(list, _represent_list)
_FlowListDumper.add_representer(str, _represent_str)
_FlowListDumper.add_representer(float, _represent_float)


def dump_robot(robot: Robot, header: str | None = None) -> str:
    """Robot file text for ``robot``; ``header`` lines become ``#`` comments on top."""
    body = yaml.dump(robot_to_dict(robot), Dumper=_FlowListDumper, sort_keys=False, width=100)
    if header:
        body = "".join(f"# {line}\n" for line in header.splitlines()) + body
    return body


def save_robot(robot: Robot, path, header: str | None = None) -> None:
    """Write ``robot`` atomically (temporary file, then rename)."""
    write_text_atomic(path, dump_robot(robot, header))
