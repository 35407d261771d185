"""Universal Robots controller calibration (``calibration.conf``) -> a well-conditioned robot.

A UR controller stores its factory kinematic calibration as corrections of its nominal
standard-DH table, section ``[mounting]`` of ``calibration.conf``::

    [mounting]
    delta_theta = [ ... 6 numbers ... ]      # rad,  theta_i = q_i + theta0_i + delta_theta_i
    delta_a     = [ ... ]                    # m,    a_i = a0_i + delta_a_i
    delta_d     = [ ... ]                    # m,    d_i = d0_i + delta_d_i
    delta_alpha = [ ... ]                    # rad,  alpha_i = alpha0_i + delta_alpha_i

The *raw controller model* (:func:`apply_ur_calibration`) is that table, nominal + delta, as an
optcal standard-DH robot (link ``Tz(d) Rz(theta) Tx(a) Rx(alpha)``, paper eq. 4).

Why the raw model is ill-conditioned
    Axes 2, 3, 4 of a UR arm are parallel by design (``alpha2 = alpha3 = 0``). On a real arm
    they are off by ~1e-3 rad, and standard DH then places frame 2 (3) at the foot of the
    common normal of two *nearly* parallel lines: ``d2`` and ``d3`` become metres to
    hundreds of metres with opposite signs (robot B: ``d2 = +303.47 m``, ``d3 = -309.88 m``),
    and ``theta2``, ``theta3`` swing by up to a radian (``theta3 = 7.13`` rad). This is the
    redundancy of Zhang et al. 2022 (the parallel, non-collinear case of their Table 1 and
    Figure 2(a)): for parallel axes ``d_{i-1}`` is redundant with ``d_i`` (only ``d2 + d3 + d4``
    is identifiable), and in the nearly parallel case the DH parameters exist but are not
    continuous in the geometry.

The re-parametrisation (:func:`well_conditioned`): Hayati's beta on the parallel pairs
    For every link ``i < N`` whose *nominal* axes ``z_{i-1}``, ``z_i`` are parallel
    (``|sin alpha0_i| < PARALLEL_TOL``) the written model uses Hayati's link
    ``Rz(theta) Tx(a) Rx(alpha) Ry(beta)`` with ``d = 0`` (SPEC section 1, ``beta`` present):
    the origin of frame ``i`` is the point ``P`` where the actual axis ``z_i`` crosses the
    plane ``z = 0`` of frame ``i-1`` (``P = c - (c_z / u_z) u`` with ``c``, ``u`` a point and the
    direction of ``z_i``), ``(theta, a)`` are the polar coordinates of ``P`` (the branch
    whose ``theta`` is nearest the nominal one, so ``a`` keeps its nominal sign), and with
    ``v = Rz(theta)^T u``: ``beta = atan2(v_x, hypot(v_y, v_z))``, ``alpha = atan2(-v_y, v_z)``,
    so that ``Rx(alpha) Ry(beta) e_z = v``. Every other link keeps its DH form. All values
    stay within a few link lengths and within ``pi`` of the nominal angles.

    Exactness: the new frame ``i`` differs from the raw one only by a screw along the same
    axis, ``G_i = F_i S_i`` with ``S_i = Tz(s_i) Rz(phi_i)``. A screw along ``z_i`` commutes
    with joint ``i+1``'s motion (``Rz(q)`` or ``Tz(q)`` about/along ``z_i``) and is absorbed
    exactly by the next link's leading ``Tz(d) Rz(theta)``: ``d_{i+1} -= s_i``,
    ``theta_{i+1} -= phi_i``. Hence ``B_1(q_1) ... B_N(q_N) = A_1(q_1) ... A_N(q_N)`` for all
    ``q`` (the product telescopes); the last link, never converted, absorbs the last screw,
    so the flange frame is unchanged and no tool frame is needed.

    Why beta and not the alternatives: MDH places its frames on the same common normals, so
    nearly parallel axes blow up its ``d`` values just the same; the reduced parametrisation
    (drop ``d2``, ``d3``, paper eq. 42) is a first-order device and cannot represent the
    actual, slightly skew axes exactly. Hayati's beta is the minimal exact change: only the
    two parallel links change form (links 4 and 6 absorb a screw in ``d``, ``theta``), and
    frames 1, 4, 5, 6 remain exactly the controller's frames.

Identifiable combinations (:func:`identifiable_combinations`)
    The paper's combinations, from optcal's numeric identifiability analysis of the nominal
    model (pose measurement, joint parameters; run by the caller, ``optcal import-ur``): for UR, ``d4`` absorbs ``d2`` and ``d3``, so
    the deltas stand for ``dd2 + dd3 + dd4``. These are first-order statements; the raw
    deltas are far from first order, so each parallel group (joints ``k .. m+1`` about
    parallel nominal axes) is also reported by its exact invariants, computed from the frames
    of the model at ``q = 0``: the axial offset of frame ``m+1`` along ``z_{k-1}`` (first
    order: ``sum d``) and the rotation about ``z_{k-1}`` from frame ``k-1`` to frame ``m+1``
    (first order: ``sum theta``, modulo ``2 pi``). The written model reproduces them exactly
    because frames ``k-1`` and ``m+1`` are unchanged by the re-parametrisation.
"""
from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import DataError, OptcalWarning
from ..io_read import read_text
from ..kinematics import kinematics_for
from ..kinematics.sampling import uniform_poses
from ..kinematics.transforms import link_matrix, rotation_angle
from ..model.layout import is_angle, kinematic_names, kinematic_slices, kinematic_vector
from ..model.robot import Joint, Robot

KIND = "UR calibration file"
UR_ALPHA = np.array([math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0])  # every UR arm, CB and e-series
SECTION = "mounting"
KEYS = ("delta_theta", "delta_a", "delta_d", "delta_alpha")
PARALLEL_TOL = 1e-6
"""Nominal axes ``z_{i-1}``, ``z_i`` count as parallel when ``|sin alpha0_i| < PARALLEL_TOL``."""

_SECTION_RE = re.compile(r"^\s*\[\s*([^\]=]*?)\s*\]\s*$")
_KEY_RE = re.compile(r"^\s*([A-Za-z_][\w.\-]*)\s*=\s*(.*?)\s*$")


@dataclass(frozen=True)
class URCalibration:
    """The ``[mounting]`` deltas of one controller calibration file (metres, radians).

    Attributes
    ----------
    path : str
    delta_theta, delta_a, delta_d, delta_alpha : tuple of float, shape ``(n_joints,)``
    status : int or None
        ``calibration_status`` when present (2 = linearised).
    lines : dict
        1-based line number of each key (for messages).
    """

    path: str
    delta_theta: tuple[float, ...]
    delta_a: tuple[float, ...]
    delta_d: tuple[float, ...]
    delta_alpha: tuple[float, ...]
    status: int | None
    lines: dict

    @property
    def n_joints(self) -> int:
        return len(self.delta_theta)


# ---- reading -------------------------------------------------------------------------------

MAX_DELTA = 1e4
"""Largest magnitude of a delta (m or rad). Real deltas of nearly parallel UR links reach hundreds
of metres (robot B: ``d2 = +303 m``); 1e4 leaves room and keeps the raw model finite."""
MAX_BYTES = 2**20
"""Largest calibration file read (1 MiB; a real one is about 1 KiB)."""


def _loc(path, line=None, key=None) -> str:
    parts = [f"{KIND} '{path}'"]
    if line is not None:
        parts.append(f"line {line}")
    if key is not None:
        parts.append(f"field '{key}'")
    return ", ".join(parts)


def _parse_list(value: str, path, line: int, key: str) -> tuple[float, ...]:
    if not value.startswith("["):
        raise DataError(f"{_loc(path, line, key)}: expected a list '[v1, v2, ...]', got {value!r}")
    if not value.endswith("]"):
        raise DataError(f"{_loc(path, line, key)}: list is not closed with ']' (truncated file?)")
    body = value[1:-1].strip()
    if not body:
        raise DataError(f"{_loc(path, line, key)}: empty list")
    out = []
    for k, item in enumerate(body.split(","), start=1):
        text = item.strip()
        try:
            v = float(text)
        except ValueError:
            v = None
        if v is None or not math.isfinite(v):
            raise DataError(f"{_loc(path, line, key)}, value {k}: expected a finite number, got {text!r}")
        if abs(v) > MAX_DELTA:
            raise DataError(f"{_loc(path, line, key)}, value {k}: |{v:g}| is larger than {MAX_DELTA:g} "
                            f"(m or rad); not a controller calibration")
        out.append(v)
    return tuple(out)


def parse_ur_calibration(text: str, path="<calibration.conf>") -> URCalibration:
    """Parse the text of a controller ``calibration.conf``.

    Other sections and other keys of ``[mounting]`` are ignored; ``#`` starts a comment.

    Raises
    ------
    DataError
        One line naming the file and the line/field: missing section or key, duplicated key,
        malformed line, unterminated list (truncated file), non-numeric or non-finite value,
        lists of different lengths.
    """
    section = None
    seen_mounting = False
    values: dict[str, tuple[float, ...]] = {}
    lines: dict[str, int] = {}
    status = None
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].rstrip()
        if not line.strip() or line.lstrip().startswith(";"):
            continue
        m = _SECTION_RE.match(line)
        if m:
            section = m.group(1)
            if section == SECTION:
                if seen_mounting:
                    raise DataError(f"{_loc(path, n)}: section [{SECTION}] appears twice")
                seen_mounting = True
            continue
        if section != SECTION:
            continue
        m = _KEY_RE.match(line)
        if not m:
            raise DataError(f"{_loc(path, n)}: malformed line {raw.strip()!r} (expected 'key = value')")
        key, value = m.group(1), m.group(2)
        if key in lines:
            raise DataError(f"{_loc(path, n, key)}: duplicated key (first on line {lines[key]})")
        lines[key] = n
        if key in KEYS:
            values[key] = _parse_list(value, path, n, key)
        elif key == "calibration_status":
            try:
                status = int(value)
            except ValueError:
                raise DataError(f"{_loc(path, n, key)}: expected an integer, got {value!r}") from None
    if not seen_mounting:
        raise DataError(f"{_loc(path)}: missing section [{SECTION}]")
    for key in KEYS:
        if key not in values:
            raise DataError(f"{_loc(path, key=key)}: missing in section [{SECTION}]")
    n_ref = len(values[KEYS[0]])
    for key in KEYS[1:]:
        if len(values[key]) != n_ref:
            raise DataError(f"{_loc(path, lines[key], key)}: {len(values[key])} values, but "
                            f"{KEYS[0]} has {n_ref} (one per joint)")
    if status is not None and status != 2:
        warnings.warn(f"{_loc(path, lines['calibration_status'], 'calibration_status')}: {status} "
                      f"(2 = linearised); the deltas may not be a finished calibration",
                      OptcalWarning, stacklevel=2)
    return URCalibration(str(path), values["delta_theta"], values["delta_a"], values["delta_d"],
                         values["delta_alpha"], status, dict(lines))


def read_ur_calibration(path) -> URCalibration:
    """Read a controller ``calibration.conf`` (see :func:`parse_ur_calibration`)."""
    return parse_ur_calibration(read_text(path, KIND, limit=MAX_BYTES), path)


# ---- the raw controller model --------------------------------------------------------------

def apply_ur_calibration(nominal: Robot, cal: URCalibration) -> Robot:
    """The controller's model: the nominal standard-DH table plus the deltas.

    Parameters
    ----------
    nominal : Robot
        Standard DH (``convention: dh``), any units; the deltas (m, rad) are converted to the
        robot's length unit. Base, tool and ``beta`` values of the nominal are kept.
    cal : URCalibration

    Returns
    -------
    Robot
        ``d = d0 + dd``, ``theta = theta0 + dtheta``, ``a = a0 + da``, ``alpha = alpha0 + dalpha``.

    Raises
    ------
    DataError
        Joint count differs from the nominal's, or the nominal is not standard DH.
    """
    src = nominal.source or nominal.name
    if cal.n_joints != nominal.n_joints:
        raise DataError(f"{_loc(cal.path, cal.lines.get(KEYS[0]), KEYS[0])}: {cal.n_joints} values, but "
                        f"nominal robot file '{src}' has {nominal.n_joints} joints")
    if nominal.convention != "dh":
        raise DataError(f"{_loc(cal.path)}: UR deltas are standard DH corrections, but nominal robot "
                        f"file '{src}' uses convention {nominal.convention!r} (use a 'dh' robot file)")
    alphas = np.array([j.alpha for j in nominal.joints])
    if nominal.n_joints == len(UR_ALPHA) and (np.max(np.abs(alphas - UR_ALPHA)) > 1e-6
                                               or any(not j.is_revolute for j in nominal.joints)):
        warnings.warn(f"nominal robot file '{src}' is not a Universal Robots arm (UR twists are "
                      f"[90, 0, 0, 90, -90, 0] deg); the controller's deltas may not belong to it",
                      OptcalWarning, stacklevel=2)
    scale = 1.0 / nominal.meters_per_length_unit
    joints = tuple(
        Joint(j.type, j.d + cal.delta_d[i] * scale, j.theta + cal.delta_theta[i], j.a + cal.delta_a[i] * scale,
              j.alpha + cal.delta_alpha[i], j.beta, j.limits)
        for i, j in enumerate(nominal.joints))
    return nominal.replace(name=f"{nominal.name} (controller calibration)", joints=joints)


# ---- exact, well-conditioned re-parametrisation --------------------------------------------

def _link(d, theta, a, alpha, beta=None) -> np.ndarray:
    """Standard DH link at q = 0, ``Tz(d) Rz(theta) Tx(a) Rx(alpha) [Ry(beta)]``, ``(4, 4)``."""
    return link_matrix("dh", d, theta, a, alpha, beta)


def _near(angle: float, ref: float) -> float:
    """``angle + 2 pi k`` within ``pi`` of ``ref``."""
    return ref + math.remainder(angle - ref, 2.0 * math.pi)


def _hayati(M: np.ndarray, nominal: Joint):
    """Hayati form of a link whose z axis is nearly parallel to the previous one.

    Parameters
    ----------
    M : ndarray, shape ``(4, 4)``
        Frame ``i`` in frame ``i-1`` (raw model, after absorbing the previous screw).
    nominal : Joint
        Picks the branch of ``(theta, a)`` and of ``alpha`` (nearest the nominal values).

    Returns
    -------
    theta, a, alpha, beta : float
    s, phi : float
        The screw ``S = M^-1 H = Tz(s) Rz(phi)`` along the axis, for the next link.
    """
    c, u = M[:3, 3], M[:3, 2]
    t = -c[2] / u[2]                      # P = c + t u lies in the plane z = 0
    px, py = c[0] + t * u[0], c[1] + t * u[1]
    th = math.atan2(py, px)
    r = math.hypot(px, py)
    cands = [(_near(th, nominal.theta), r), (_near(th + math.pi, nominal.theta), -r)]
    theta, a = min(cands, key=lambda ta: (abs(ta[0] - nominal.theta), -ta[1] * math.copysign(1.0, nominal.a)))
    ct, st = math.cos(theta), math.sin(theta)
    v = (ct * u[0] + st * u[1], -st * u[0] + ct * u[1], u[2])
    beta = math.atan2(v[0], math.hypot(v[1], v[2]))
    alpha = _near(math.atan2(-v[1], v[2]), nominal.alpha)
    H = _link(0.0, theta, a, alpha, beta)
    S_rot = M[:3, :3].T @ H[:3, :3]
    phi = math.atan2(S_rot[1, 0], S_rot[0, 0])
    return theta, a, alpha, beta, t, phi


def parallel_links(nominal: Robot) -> list[int]:
    """0-based links ``i < N-1`` whose nominal axes ``z_{i-1}``, ``z_i`` are parallel (standard DH)."""
    return [i for i, j in enumerate(nominal.joints[:-1]) if abs(math.sin(j.alpha)) < PARALLEL_TOL]


def well_conditioned(raw: Robot, nominal: Robot) -> Robot:
    """An exactly equivalent robot with Hayati ``beta`` on the nominally parallel links.

    See the module docstring for the construction and the proof of exactness.

    Parameters
    ----------
    raw : Robot
        Standard DH, e.g. :func:`apply_ur_calibration`.
    nominal : Robot
        Same joints; decides which links are parallel and the angle branches.

    Returns
    -------
    Robot
        Same units, base and tool; converted links have ``d = 0`` and a ``beta``; every angle
        within ``pi`` of its nominal value. Flange pose equal to ``raw``'s for every ``q`` up to
        round-off.
    """
    convert = set(parallel_links(nominal))
    s_prev, phi_prev = 0.0, 0.0
    joints = []
    for i, (j, nom) in enumerate(zip(raw.joints, nominal.joints)):
        d, theta = j.d - s_prev, j.theta - phi_prev
        if i in convert:
            theta, a, alpha, beta, s_prev, phi_prev = _hayati(_link(d, theta, j.a, j.alpha, j.beta), nom)
            joints.append(Joint(j.type, 0.0, theta, a, alpha, beta, j.limits))
        else:
            s_prev, phi_prev = 0.0, 0.0
            joints.append(Joint(j.type, d, _near(theta, nom.theta), j.a, j.alpha, j.beta, j.limits))
    return raw.replace(name=f"{nominal.name}-calibrated", joints=tuple(joints))


# ---- checks and reports --------------------------------------------------------------------

def flange_difference(robot_a: Robot, robot_b: Robot, count: int = 1000, seed=0) -> tuple[float, float]:
    """Largest flange-pose difference of two robots over random joint vectors.

    Parameters
    ----------
    robot_a, robot_b : Robot
        Same joint count; poses are drawn within ``robot_a``'s limits.
    count : int
    seed : int

    Returns
    -------
    max_position_diff : float
        Robot length unit.
    max_rotation_diff : float
        Radians (angle of ``R_a^T R_b``).
    """
    Q = uniform_poses(robot_a, count, seed)
    Ta = kinematics_for(robot_a).fk(Q, kinematic_vector(robot_a))
    Tb = kinematics_for(robot_b).fk(Q, kinematic_vector(robot_b))
    dpos = np.linalg.norm(Ta[:, :3, 3] - Tb[:, :3, 3], axis=1)
    drot = rotation_angle(Ta[:, :3, :3], Tb[:, :3, :3])
    return float(dpos.max()), float(np.abs(drot).max())


def parallel_groups(nominal: Robot) -> list[list[int]]:
    """Runs of parallel links, as 0-based link lists ``[k, ..., m]`` (joints ``k .. m+1`` rotate
    about parallel nominal axes ``z_{k-1} .. z_m``)."""
    groups: list[list[int]] = []
    for i in parallel_links(nominal):
        if groups and groups[-1][-1] == i - 1:
            groups[-1].append(i)
        else:
            groups.append([i])
    return groups


def group_invariants(robot: Robot, group: list[int]) -> tuple[float, float]:
    """Exact invariants of a parallel group at ``q = 0``.

    With ``E = F_{m+1} Rx(alpha_{m+1})^-1`` (frame ``m+1`` before its alpha rotation: z along
    the group's last parallel axis ``z_m``, x along the common normal ``x_{m+1}``) and
    ``T = F_{k-1}^-1 E``:

    Returns
    -------
    axial : float
        ``T[2, 3]``, the z coordinate of the origin of frame ``m+1`` in frame ``k-1`` (first
        order: ``sum d`` over joints ``k .. m+1``), length unit.
    twist : float
        ``atan2(T10 - T01, T00 + T11)``, the rotation about ``z_{k-1}`` from frame ``k-1`` to
        ``E`` (first order: ``sum theta``; error second order in the tilts), radians.
    """
    F = np.eye(4)
    for j in robot.joints[:group[0]]:
        F = F @ _link(j.d, j.theta, j.a, j.alpha, j.beta)
    T = np.eye(4)
    for j in robot.joints[group[0]:group[-1] + 1]:
        T = T @ _link(j.d, j.theta, j.a, j.alpha, j.beta)
    last = robot.joints[group[-1] + 1]
    T = T @ _link(last.d, last.theta, last.a, 0.0)
    twist = math.atan2(T[1, 0] - T[0, 1], T[0, 0] + T[1, 1])
    return float(T[2, 3]), twist


def identifiable_combinations(nominal: Robot, raw: Robot, written: Robot, combinations: dict) -> dict:
    """The identifiable combinations the deltas stand for, raw and written (file units).

    Parameters
    ----------
    nominal, raw, written : Robot
    combinations : dict
        ``{kept: {name: coef}}``, the identifiable combinations of the nominal model in file
        units: ``identifiability(ParameterLayout.for_robot(nominal), "pose")
        .combinations_file_units()`` (:func:`optcal.analysis.numeric.identifiability`, pose
        measurement, joint parameters); the caller runs that analysis.

    Returns
    -------
    dict
        ``linear``: ``{kept: {"terms": {name: coef}, "raw": value, "written": value}}``, each
        combination of ``combinations`` with two or more terms evaluated on the deltas
        ``model - nominal`` of the same names;
        ``groups``: per parallel group, the first-order sums of the raw deltas (``sum_d``,
        ``sum_theta`` modulo 2 pi) and the exact invariants (:func:`group_invariants`) of the
        raw and the written model, as deltas from the nominal.
    """
    f = nominal.angle_factor
    nominal_values = _by_name(nominal)

    def delta(robot, name):
        diff = _by_name(robot)[name] - nominal_values[name]
        return float(diff * (f if is_angle(name) else 1.0))

    linear = {}
    for kept, terms in combinations.items():
        if len(terms) < 2:
            continue
        linear[kept] = {"terms": terms,
                        "raw": sum(c * delta(raw, n) for n, c in terms.items()),
                        "written": sum(c * delta(written, n) for n, c in terms.items())}
    groups = []
    for g in parallel_groups(nominal):
        joints = list(range(g[0] + 1, g[-1] + 3))          # 1-based joints k .. m+1
        ax0, tw0 = group_invariants(nominal, g)
        ax_r, tw_r = group_invariants(raw, g)
        ax_w, tw_w = group_invariants(written, g)
        sum_d = sum(raw.joints[i - 1].d - nominal.joints[i - 1].d for i in joints)
        sum_t = sum(raw.joints[i - 1].theta - nominal.joints[i - 1].theta for i in joints)
        groups.append({
            "joints": joints,
            "sum_d": {"name": " + ".join(f"dd{i}" for i in joints), "raw": sum_d},
            "sum_theta": {"name": " + ".join(f"dtheta{i}" for i in joints) + " (mod 2 pi)",
                          "raw": math.remainder(sum_t, 2 * math.pi) * f},
            "axial_offset": {"raw": ax_r - ax0, "written": ax_w - ax0},
            "twist": {"raw": math.remainder(tw_r - tw0, 2 * math.pi) * f,
                      "written": math.remainder(tw_w - tw0, 2 * math.pi) * f},
        })
    return {"linear": linear, "groups": groups}


def _by_name(robot: Robot) -> dict[str, float]:
    """Kinematic vector of ``robot`` by name (internal units)."""
    return dict(zip(kinematic_names(robot), kinematic_vector(robot)))


def largest_parameters(robot: Robot) -> dict:
    """Largest ``|length|`` and ``|angle|`` among the joint parameters (file units), with names."""
    names = kinematic_names(robot)[kinematic_slices(robot).chain]
    vals = kinematic_vector(robot)[:len(names)]
    out = {}
    for kind, angle in (("length", False), ("angle", True)):
        idx = [k for k, n in enumerate(names) if is_angle(n) == angle]
        k = max(idx, key=lambda m: abs(vals[m]))
        factor = robot.angle_factor if angle else 1.0
        out[kind] = {"name": names[k], "value": float(vals[k] * factor)}
    return out
