"""The paper's analytic redundancy rules (Zhang, Guo & Li 2022, Table 1, eq. 21-34), as data.

Each :class:`Rule` names the condition on the nominal DH values, the measurement it needs, the
paper's equation and the physical meaning of section IV; applied to a robot it yields
:class:`Relation` s, linear identities between Jacobian columns that hold at *every* pose::

    J_redundant = sum_name  coefficient * J_name        (internal units: radians, length unit)

Index convention
    The paper writes the conditions for "joint i" with ``alpha_{i-1}``, the twist between
    the axes ``z_{i-2}`` and ``z_{i-1}`` of joints ``i-1`` and ``i``. In a robot file that twist is
    the ``alpha`` of row ``k = i-1`` (standard DH, ``A_k = Tz(d_k) Rz(theta_k) Tx(a_k) Rx(alpha_k)``
    with joint ``k`` turning about ``z_{k-1}``). So the rules are anchored on file row ``k``:
    ``alpha_k in {0, 180 deg}`` makes the axes of joints ``k`` and ``k+1`` parallel and the
    redundant parameters are ``d_k`` (and ``theta_k``), absorbed by ``d_{k+1}`` (``theta_{k+1}``).
    The paper robot: ``alpha2 = 0, a2 = 705`` -> ``d2`` redundant with ``d3`` (eq. 27, 42).

The rules (``s = sin alpha, c = cos alpha``)

=================  =========  ===========  ==================================================
rule               equation   measure      relation (file rows)
=================  =========  ===========  ==================================================
parallel           27         both         ``s_k = 0, a_k != 0``: ``J_d(k) = c_k J_d(k+1)``
collinear          29         both         ``s_k = 0, a_k = 0``: also ``J_theta(k) = c_k J_theta(k+1)``
end-twist          30         position     ``a_N != 0``: ``J_alpha(N) = 0``
end-on-axis        31, 33,    position     ``a_N = 0, d_N != 0``: ``J_alpha(N) = J_theta(N) = 0``,
                   34                      ``J_theta(N-1) = d_N s J_a(N-1) - (a c / d_N) J_alpha(N-1) - a s J_d(N)``,
                                           ``J_d(N-1) = -(s / d_N) J_alpha(N-1) + c J_d(N)``
                                           (``a = a_{N-1}``, ``s, c`` of ``alpha_{N-1}``)
=================  =========  ===========  ==================================================

The printed eq. 31 is garbled; the coefficients above are derived in ``docs/redundancy.md``
(with ``a_N = 0`` the measured point is ``P = O_{N-1} + d_N z_{N-1}``; in frame ``N-1``,
``dP/dalpha = -d_N y``, ``dP/da = x``, ``dP/dd_N = z``, ``dP/dd_{N-1} = s y + c z`` and
``dP/dtheta_{N-1} = d_N s x + a c y - a s z``). They reduce to eq. 33 for ``alpha_{N-1} = 0``
(``J_theta = -(a/d_N) J_alpha``, ``J_d = J_d(N)``) and to eq. 34 for ``alpha_{N-1} = 90 deg``
(``J_theta = d_N J_a - a J_d(N)``, ``J_d = -(1/d_N) J_alpha``); the tests prove them against the
numeric null space for arbitrary ``alpha_{N-1}``.

In every relation the redundant parameter is the one the numeric preference
(:func:`optcal.analysis.basis.preference_order`) would drop: the earlier joint, and within a
joint ``d``/``theta`` before ``a``/``alpha``, so analytic and numeric results compare name by name.

Coverage: standard-DH revolute chains without ``beta`` and without calibrated base/tool frames;
for position data the measured point must be the origin of frame ``N`` (no tool offset), with
``a_N, d_N`` not both zero and the last two axes not collinear when ``a_N = 0`` (then the point
also lies on the axis of joint ``N-1`` and further redundancies cascade). Anything else is
reported by :func:`coverage` and left to the numeric analysis. The identifiability of a layout
from these relations alone is :func:`optcal.analysis.analytic.analytic_redundancy`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..measurement_types.registry import rotation_rows
from ..model.layout import ParameterLayout
from ..model.robot import Robot

ANGLE_TOL = 1e-9
"""``|sin alpha| <= ANGLE_TOL``: the axes are taken as parallel (alpha = 0 or 180 deg)."""

LENGTH_RTOL = 1e-9
"""``|a| <= LENGTH_RTOL * L`` (L the characteristic length): the length is taken as zero."""

_SNAP = 1e-12


@dataclass(frozen=True)
class Rule:
    """One row of the paper's Table 1.

    Attributes
    ----------
    key : str
        Short identifier (``'parallel'``, ``'collinear'``, ``'end-twist'``, ``'end-on-axis'``).
    title : str
        One-line description of the configuration.
    equation : str
        The paper's equation number(s).
    measures : tuple of str
        Measurements under which the rule holds.
    condition : str
        The condition in file-row notation.
    meaning : str
        The physical meaning (paper section IV).
    anchor : {'pair', 'last'}
        ``'pair'``: tested on rows ``k = 1 .. N-1`` (axes of joints ``k`` and ``k+1``);
        ``'last'``: tested on row ``N`` only.
    applies : callable ``(Geometry, k) -> bool``
    relations : callable ``(Geometry, k) -> list of (redundant, {name: coefficient})``
    """

    key: str
    title: str
    equation: str
    measures: tuple[str, ...]
    condition: str
    meaning: str
    anchor: str
    applies: Callable
    relations: Callable


@dataclass(frozen=True)
class Relation:
    """``J_redundant = sum coefficient * J_name`` at every pose (internal units).

    Attributes
    ----------
    redundant : str
        Parameter declared redundant.
    terms : dict
        ``{name: coefficient}``; empty for a zero column.
    rule : Rule
    joint : int
        The file row the rule was anchored on.
    detail : str
        The instance, with the nominal values, e.g.
        ``"alpha2 = 0 deg, a2 = 705 mm: axes of joints 2 and 3 parallel"``.
    """

    redundant: str
    terms: dict
    rule: Rule
    joint: int
    detail: str

    def names(self) -> tuple[str, ...]:
        """The redundant parameter, then the parameters of the right-hand side."""
        return (self.redundant, *self.terms)

    def vector(self, layout: ParameterLayout) -> np.ndarray:
        """The null vector ``e_redundant - sum c e_name`` on ``layout``'s parameters, shape ``(n,)``.

        Raises
        ------
        ModelError
            If a parameter of the relation is not in the layout.
        """
        v = np.zeros(layout.n)
        v[layout.index(self.redundant)] = 1.0
        for name, c in self.terms.items():
            v[layout.index(name)] -= c
        return v

    def describe(self) -> str:
        """``"d2 = +1 d3"``-like text of the relation (internal units)."""
        if not self.terms:
            return f"J_{self.redundant} = 0"
        rhs = " ".join(f"{c:+.6g} J_{n}" for n, c in self.terms.items())
        return f"J_{self.redundant} = {rhs}"


class Geometry:
    """Nominal DH values of a robot with the tolerance tests the rules use.

    Parameters
    ----------
    robot : Robot
    """

    def __init__(self, robot: Robot):
        self.robot = robot
        self.N = robot.n_joints
        self.L = robot.characteristic_length()

    def joint(self, k: int):
        return self.robot.joints[k - 1]

    def sin(self, k: int) -> float:
        return _snap(math.sin(self.joint(k).alpha))

    def cos(self, k: int) -> float:
        return _snap(math.cos(self.joint(k).alpha))

    def parallel(self, k: int) -> bool:
        """Axes of joints ``k`` and ``k+1`` parallel (``alpha_k`` = 0 or 180 deg)."""
        return abs(math.sin(self.joint(k).alpha)) <= ANGLE_TOL

    def zero(self, value: float) -> bool:
        return abs(value) <= LENGTH_RTOL * self.L

    def fmt_angle(self, k: int, field: str = "alpha") -> str:
        r = self.robot
        return f"{field}{k} = {getattr(self.joint(k), field) * r.angle_factor:g} {r.angle_unit}"

    def fmt_length(self, k: int, field: str) -> str:
        return f"{field}{k} = {getattr(self.joint(k), field):g} {self.robot.length_unit}"


def _snap(x: float) -> float:
    """Round-off of sin/cos at multiples of 90 deg to exact 0 / +-1."""
    if abs(x) < _SNAP:
        return 0.0
    if abs(abs(x) - 1.0) < _SNAP:
        return math.copysign(1.0, x)
    return x


# ---- the rules (paper Table 1) -------------------------------------------------------------

def _parallel_rel(g: Geometry, k: int):
    return [(f"d{k}", {f"d{k + 1}": g.cos(k)})]


def _collinear_rel(g: Geometry, k: int):
    return [(f"d{k}", {f"d{k + 1}": g.cos(k)}), (f"theta{k}", {f"theta{k + 1}": g.cos(k)})]


def _end_twist_rel(g: Geometry, k: int):
    return [(f"alpha{k}", {})]


def _end_on_axis_rel(g: Geometry, k: int):
    rels = [(f"alpha{k}", {}), (f"theta{k}", {})]
    if k >= 2:
        j = k - 1
        s, c, a, dN = g.sin(j), g.cos(j), g.joint(j).a, g.joint(k).d
        theta = {f"a{j}": dN * s, f"alpha{j}": -a * c / dN, f"d{k}": -a * s}
        d = {f"alpha{j}": -s / dN, f"d{k}": c}
        rels += [(f"theta{j}", theta), (f"d{j}", d)]
    return rels


RULES: tuple[Rule, ...] = (
    Rule(key="parallel", title="parallel, not collinear, adjacent axes", equation="27",
         measures=("position", "pose"),
         condition="alpha_k = 0 or 180 deg and a_k != 0 (k < N)",
         meaning="the axes of joints k and k+1 are parallel: a translation d_k along axis z_{k-1} "
                 "and a translation d_{k+1} along axis z_k move the end frame the same way (or the "
                 "opposite way); only their sum is identifiable (paper Fig. 2a)",
         anchor="pair",
         applies=lambda g, k: g.parallel(k) and not g.zero(g.joint(k).a),
         relations=_parallel_rel),
    Rule(key="collinear", title="collinear adjacent axes", equation="29",
         measures=("position", "pose"),
         condition="alpha_k = 0 or 180 deg and a_k = 0 (k < N)",
         meaning="the axes of joints k and k+1 coincide: the translations d_k, d_{k+1} along them and "
                 "the rotations theta_k, theta_{k+1} about them have the same (or opposite) effect "
                 "(paper Fig. 2b)",
         anchor="pair",
         applies=lambda g, k: g.parallel(k) and g.zero(g.joint(k).a),
         relations=_collinear_rel),
    Rule(key="end-twist", title="position only, end point off the last axis", equation="30",
         measures=("position",),
         condition="a_N != 0",
         meaning="the measured point lies on axis x_N: the rotation alpha_N about x_N changes only the "
                 "end orientation, not the end position",
         anchor="last",
         applies=lambda g, k: not g.zero(g.joint(k).a),
         relations=_end_twist_rel),
    Rule(key="end-on-axis", title="position only, end point on the last joint axis",
         equation="31 (33 for alpha_{N-1} = 0, 34 for alpha_{N-1} = 90 deg)",
         measures=("position",),
         condition="a_N = 0 and d_N != 0",
         meaning="the measured point lies on the last joint axis z_{N-1} (and on x_N): theta_N and "
                 "alpha_N do not move it; only the position and direction of that axis matter, so "
                 "theta_{N-1} and d_{N-1} act on the point like a combination of a_{N-1}, alpha_{N-1} "
                 "and d_N (paper Fig. 3, 4)",
         anchor="last",
         applies=lambda g, k: g.zero(g.joint(k).a) and not g.zero(g.joint(k).d),
         relations=_end_on_axis_rel),
)
"""Paper Table 1, in the order the rules are applied."""

RULES_BY_KEY = {r.key: r for r in RULES}


def _detail(g: Geometry, rule: Rule, k: int) -> str:
    if rule.anchor == "pair":
        kind = "collinear" if rule.key == "collinear" else "parallel"
        return (f"{g.fmt_angle(k)}, {g.fmt_length(k, 'a')}: axes of joints {k} and {k + 1} {kind} "
                f"(paper's i = {k + 1})")
    if rule.key == "end-twist":
        return f"{g.fmt_length(k, 'a')} != 0: the end point is off the last joint axis"
    text = f"{g.fmt_length(k, 'a')}, {g.fmt_length(k, 'd')}"
    if k >= 2:
        text += f", {g.fmt_angle(k - 1)}, {g.fmt_length(k - 1, 'a')}"
    return text + ": the end point is on the last joint axis"


def coverage(robot: Robot, measure: str, *, base: bool = False, tool: bool = False) -> tuple[bool, list[str]]:
    """Whether the rules describe every redundancy of this set-up, and why not.

    Parameters
    ----------
    robot : Robot
    measure : {'position', 'pose'}
    base, tool : bool
        Whether the base / tool frame parameters are calibrated.

    Returns
    -------
    covered : bool
    notes : list of str
        One reason per uncovered feature (empty when covered).
    """
    notes = []
    g = Geometry(robot)
    if robot.convention != "dh":
        notes.append(f"convention '{robot.convention}': the rules are derived for standard DH "
                     f"(paper eq. 4); numeric result governs")
    for k, j in enumerate(robot.joints, start=1):
        if not j.is_revolute:
            notes.append(f"joint {k} is prismatic: the rules cover revolute chains; numeric result governs")
        if j.beta is not None:
            notes.append(f"joint {k} has a Hayati beta: not in the paper's DH model; numeric result governs")
    if base:
        notes.append("base frame calibrated: the rules cover joint parameters only; numeric result governs")
    if tool:
        notes.append("tool frame calibrated: the rules cover joint parameters only; numeric result governs")
    if not rotation_rows(measure) and robot.convention == "dh":
        N = g.N
        last = g.joint(N)
        if robot.tool is not None and any(v != 0.0 for v in robot.tool.xyz):
            notes.append("the fixed tool frame moves the measured point off the origin of frame N: "
                         "the position rules (eq. 30, 31) do not apply; numeric result governs")
        elif g.zero(last.a) and g.zero(last.d):
            notes.append(f"a{N} = d{N} = 0: the measured point is the origin of frame {N - 1}, where "
                         f"the rules of eq. 30-31 do not describe every redundancy; numeric result governs")
        elif g.zero(last.a) and N >= 2 and g.parallel(N - 1) and g.zero(g.joint(N - 1).a):
            notes.append(f"a{N} = 0 and the axes of joints {N - 1} and {N} are collinear: the measured "
                         f"point lies on the axis of joint {N - 1} too and the redundancy cascades "
                         f"beyond eq. 31; numeric result governs")
    return (not notes), notes


def rule_instances(robot: Robot, measure: str) -> dict[str, list[Relation]]:
    """``{parameter: [Relation, ...]}``: every rule instance declaring the parameter redundant.

    Parameters are in order of first appearance (rule order of :data:`RULES`, then row order).
    """
    g = Geometry(robot)
    out: dict[str, list[Relation]] = {}
    for rule in RULES:
        if measure not in rule.measures:
            continue
        rows = range(1, g.N) if rule.anchor == "pair" else (g.N,)
        for k in rows:
            if not rule.applies(g, k):
                continue
            for redundant, terms in rule.relations(g, k):
                terms = {n: float(c) for n, c in terms.items() if c != 0.0}
                out.setdefault(redundant, []).append(Relation(redundant, terms, rule, k, _detail(g, rule, k)))
    return out


def relations(robot: Robot, measure: str) -> list[Relation]:
    """One relation per redundant parameter (the first rule instance of :func:`rule_instances`).

    When two rules give a relation for the same parameter (``d_{N-1}`` from eq. 27 and eq. 31
    when ``alpha_{N-1} = 0``) they coincide; the first, in :data:`RULES` order, is kept.

    Returns
    -------
    list of Relation
    """
    return [rels[0] for rels in rule_instances(robot, measure).values()]
