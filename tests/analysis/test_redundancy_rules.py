"""The paper's analytic rules (optcal.analysis.rules) against the numeric null space.

Every relation a rule states, ``J_r = sum c J_n``, is checked as the vector ``e_r - sum c e_n``
against the identification Jacobian of fresh random poses; eq. 31 for arbitrary alpha_{N-1},
reducing to eq. 33 (alpha = 0) and eq. 34 (alpha = 90 deg); every catalog robot analytic vs
numeric where the rules claim coverage.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from optcal.analysis.numeric import identifiability
from optcal.analysis.redundancy import analyze, compare
from optcal.analysis.analytic import analytic_redundancy
from optcal.analysis.rules import RULES, coverage, relations, rule_instances
from optcal.kinematics import kinematics_for
from optcal.kinematics.sampling import uniform_poses
from optcal.model import Joint, ParameterLayout, Robot, load_robot

from ..conftest import ROBOTS, robot_files

DEG = math.pi / 180


def _robot(rows, *, name="test", length_unit="mm", tool=None):
    """Standard-DH revolute robot from rows (d, theta_deg, a, alpha_deg)."""
    joints = tuple(Joint("revolute", d, th * DEG, a, al * DEG, None, (-math.pi, math.pi))
                   for d, th, a, al in rows)
    return Robot(name, "dh", length_unit, "deg", joints, tool=tool)


def _assert_same_combinations(a, b):
    assert set(a) == set(b)
    for kept in a:
        assert a[kept] == pytest.approx(b[kept], rel=1e-9, abs=1e-12), kept


def _residual(robot, rel, measure, n=40, seed=7):
    """max |J v| / max column norm for the relation vector v at fresh poses."""
    layout = ParameterLayout.for_robot(robot)
    J = kinematics_for(layout).identification_jacobian(uniform_poses(robot, n, seed), layout, measure)
    v = np.zeros(layout.n)
    v[layout.index(rel.redundant)] = 1.0
    for name, c in rel.terms.items():
        v[layout.index(name)] -= c
    return np.abs(J @ v).max() / np.linalg.norm(J, axis=0).max()


@pytest.mark.parametrize("measure", ["position", "pose"])
def test_every_relation_on_the_paper_robot_is_a_null_vector(paper_robot, measure):
    rels = relations(paper_robot, measure)
    assert rels
    for rel in rels:
        assert _residual(paper_robot, rel, measure) < 1e-12, rel.describe()


def test_paper_robot_rule_instances_follow_the_file_rows(paper_robot):
    """alpha2 = 0, a2 = 705 -> d2 redundant with d3 (eq. 27); a6 = 0, d6 = 85, alpha5 = 90 deg ->
    theta5, d5 via a5, alpha5 (eq. 34); theta6, alpha6 zero columns."""
    by_name = {r.redundant: r for r in relations(paper_robot, "position")}
    assert set(by_name) == {"d2", "theta5", "d5", "theta6", "alpha6"}
    d2 = by_name["d2"]
    assert d2.rule.key == "parallel" and d2.rule.equation == "27" and d2.joint == 2
    assert d2.terms == {"d3": 1.0}
    assert "axes of joints 2 and 3 parallel" in d2.detail
    assert by_name["theta5"].terms == pytest.approx({"a5": 85.0})
    assert by_name["d5"].terms == pytest.approx({"alpha5": -1 / 85})
    assert by_name["theta6"].terms == {} and by_name["alpha6"].terms == {}
    assert {r.rule.key for r in relations(paper_robot, "pose")} == {"parallel"}


# alpha_{N-1} (deg), a_{N-1}: eq. 31 for any twist; (0, 0) and (180, 0) are the collinear cascade
EQ31_CASES = [(a, al) for al in (0, 30, 90, 135, 180, -60, -90, 12.5) for a in (0.0, 150.0)
              if not (a == 0.0 and al in (0, 180))]


@pytest.mark.parametrize("a_prev, alpha_prev", EQ31_CASES)
def test_eq31_for_any_twist(a_prev, alpha_prev):
    robot = _robot([(400, 0, 50, -90), (0, -90, 600, 0), (0, 0, 120, -90), (700, 0, a_prev, alpha_prev),
                    (90, 0, 0, 0)])
    inst = rule_instances(robot, "position")
    end = {name: next(r for r in rels if r.rule.key == "end-on-axis") for name, rels in inst.items()
           if any(r.rule.key == "end-on-axis" for r in rels)}
    assert set(end) == {"theta4", "d4", "theta5", "alpha5"}
    s, c = math.sin(alpha_prev * DEG), math.cos(alpha_prev * DEG)
    th, d = end["theta4"], end["d4"]
    expect_th = {"a4": 90 * s, "alpha4": -a_prev * c / 90, "d5": -a_prev * s}
    expect_d = {"alpha4": -s / 90, "d5": c}
    assert th.terms == pytest.approx({k: v for k, v in expect_th.items() if abs(v) > 1e-12}, abs=1e-12)
    assert d.terms == pytest.approx({k: v for k, v in expect_d.items() if abs(v) > 1e-12}, abs=1e-12)
    if alpha_prev in (0, 180):  # eq. 27 states the same relation for d4 and is listed first
        assert inst["d4"][0].rule.key == "parallel" and inst["d4"][0].terms == pytest.approx(d.terms)
    for rel in (th, d, end["theta5"], end["alpha5"]):
        assert _residual(robot, rel, "position") < 1e-12, rel.describe()
    rep = analyze(robot, "position", with_completeness=False)
    assert rep.agree, (rep.analytic.dropped, rep.numeric.dropped)


def test_eq31_reduces_to_eq33_and_eq34():
    # eq. 33, alpha_{N-1} = 0: J_theta(N-1) = -(a_{N-1}/d_N) J_alpha(N-1), J_d(N-1) = J_d(N)
    r33 = _robot([(300, 0, 0, 90), (0, 0, 400, 0), (80, 0, 0, 0)])
    rels = {r.redundant: r for r in relations(r33, "position")}
    assert rels["theta2"].terms == pytest.approx({"alpha2": -400 / 80})
    assert rels["d2"].terms == pytest.approx({"d3": 1.0})
    # eq. 34, alpha_{N-1} = 90 deg: J_theta(N-1) = d_N J_a(N-1) - a_{N-1} J_d(N), J_d(N-1) = -(1/d_N) J_alpha(N-1)
    r34 = _robot([(300, 0, 0, 90), (0, 0, 400, 90), (80, 0, 0, 0)])
    rels = {r.redundant: r for r in relations(r34, "position")}
    assert rels["theta2"].terms == pytest.approx({"a2": 80.0, "d3": -400.0})
    assert rels["d2"].terms == pytest.approx({"alpha2": -1 / 80})
    for robot in (r33, r34):
        for rel in relations(robot, "position"):
            assert _residual(robot, rel, "position") < 1e-12, rel.describe()


def test_antiparallel_axes_flip_the_sign():
    robot = _robot([(300, 0, 200, 180), (50, 0, 300, 90), (60, 0, 100, 0)])
    rel = {r.redundant: r for r in relations(robot, "pose")}["d1"]
    assert rel.terms == {"d2": -1.0}
    assert _residual(robot, rel, "pose") < 1e-12
    assert analyze(robot, "pose", with_completeness=False).agree


def test_collinear_axes():
    robot = _robot([(300, 0, 0, 90), (100, 0, 0, 0), (50, 30, 400, 90), (80, 0, 100, 0)])
    rels = {r.redundant: r for r in relations(robot, "pose")}
    assert rels["d2"].rule.key == rels["theta2"].rule.key == "collinear"
    assert rels["theta2"].terms == {"theta3": 1.0}
    num = identifiability(ParameterLayout.for_robot(robot), "pose")
    assert set(num.dropped) == {"d2", "theta2"}
    assert analyze(robot, "pose", with_completeness=False).agree


def test_position_rule_for_a_nonzero_last_length():
    robot = _robot([(300, 0, 0, 90), (0, 0, 400, 0), (0, 0, 100, 0)])
    rels = {r.redundant: r for r in relations(robot, "position")}
    assert rels["alpha3"].rule.key == "end-twist" and rels["alpha3"].rule.equation == "30"
    assert "theta3" not in rels


@pytest.mark.parametrize("path", robot_files(), ids=lambda p: p.stem)
@pytest.mark.parametrize("measure", ["position", "pose"])
def test_catalog_analytic_vs_numeric(path, measure):
    robot = load_robot(path)
    rep = analyze(robot, measure, with_completeness=False)
    if not rep.analytic.covered:
        assert rep.agree is None and rep.analytic.notes
        return
    assert rep.agree, (rep.analytic.dropped, rep.numeric.dropped, rep.agreement)
    assert rep.analytic.rank == rep.numeric.rank
    _assert_same_combinations(rep.analytic.combinations_file_units(), rep.numeric.combinations_file_units())
    # the analytic null space annihilates the Jacobian at fresh poses (each combination checked)
    layout = rep.layout
    J = kinematics_for(layout).identification_jacobian(uniform_poses(robot, 40, 9), layout, measure)
    assert np.abs(J @ rep.analytic.null_space).max(initial=0.0) < 1e-9 * np.linalg.norm(J, axis=0).max()


@pytest.mark.parametrize("stem, measure, fragment", [
    ("franka_panda", "pose", "convention 'mdh'"),
    ("stanford_arm", "pose", "joint 3 is prismatic"),
    ("adept_cobra600", "position", "joint 3 is prismatic"),
    ("puma560", "position", "a6 = d6 = 0"),
])
def test_uncovered_robots_say_why(stem, measure, fragment):
    res = analytic_redundancy(ParameterLayout.for_robot(load_robot(ROBOTS / f"{stem}.yaml")), measure)
    assert not res.covered and res.rank is None
    assert any(fragment in n for n in res.notes)


def test_coverage_of_frames_tool_offset_and_collinear_end(paper_robot):
    assert coverage(paper_robot, "position") == (True, [])
    assert not coverage(paper_robot, "pose", base=True)[0]
    assert not coverage(paper_robot, "pose", tool=True)[0]
    from optcal.model import Frame

    offset = paper_robot.replace(tool=Frame((0, 0, 100), (0, 0, 0)))
    ok, notes = coverage(offset, "position")
    assert not ok and "tool frame moves the measured point" in notes[0]
    assert coverage(offset, "pose") == (True, [])
    cascade = _robot([(300, 0, 0, 90), (100, 0, 0, 0), (80, 0, 0, 0)])
    ok, notes = coverage(cascade, "position")
    assert not ok and "collinear" in notes[0]


def test_free_subset_analytic_and_numeric_agree(paper_robot):
    """With d3 fixed, d2 is identifiable again (the relation needs both)."""
    names = [n for n in ParameterLayout.for_robot(paper_robot).names if n != "d3"]
    layout = ParameterLayout.for_robot(paper_robot, free=names)
    ana = analytic_redundancy(layout, "position")
    num = identifiability(layout, "position")
    assert "d2" in num.kept and "d2" in ana.kept
    assert compare(num, ana).agree


def test_rules_table_is_complete():
    keys = {r.key: r for r in RULES}
    assert set(keys) == {"parallel", "collinear", "end-twist", "end-on-axis"}
    assert keys["parallel"].equation == "27" and keys["collinear"].equation == "29"
    assert keys["end-twist"].measures == ("position",)
    assert all(r.meaning and r.condition for r in RULES)


def test_reasons_cover_every_redundant_parameter(paper_robot):
    rep = analyze(paper_robot, "position", with_completeness=False)
    reasons = rep.reasons()
    assert set(reasons) == set(rep.numeric.dropped)
    assert reasons["d2"]["rule"] == "parallel" and "parallel" in reasons["d2"]["meaning"]
    assert reasons["theta5"]["equation"].startswith("31")
    # an uncovered robot still quotes a rule when the numeric null space confirms it
    puma = analyze(load_robot(ROBOTS / "puma560.yaml"), "position", with_completeness=False)
    r = puma.reasons()
    assert r["d2"]["kind"] == "rule" and r["theta6"]["kind"] == "zero-column"
    assert any(v["kind"] == "numeric" for v in r.values())


def test_fixed_frames_keep_the_rules_valid(paper_robot):
    """A fixed base frame and (for pose data) a fixed tool offset do not change the null space;
    a tool rotation without offset keeps the position rules."""
    from optcal.model import Frame

    base = Frame((100, 0, 50), (0.1, 0, 0.5))
    with_offset = paper_robot.replace(base=base, tool=Frame((10, 20, 100), (0.1, 0.2, 0.3)))
    rotated = paper_robot.replace(base=base, tool=Frame((0, 0, 0), (0.3, 0.1, 0.2)))
    pose = analyze(with_offset, "pose", with_completeness=False)
    assert pose.agree and pose.numeric.dropped == ("d2",)
    pos = analyze(rotated, "position", with_completeness=False)
    assert pos.agree and pos.numeric.rank == 19
