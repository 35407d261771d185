"""Numeric identifiability (optcal.analysis.numeric): rank, kept set, combinations, null space,
bad input. The expected sets are the paper's (Zhang, Guo & Li 2022, sec. V, eq. 39-42)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from optcal.analysis.basis import preference_order
from optcal.analysis.numeric import DEFAULT_RTOL, identifiability
from optcal.errors import ProblemError
from optcal.kinematics import kinematics_for, scaled_jacobian
from optcal.kinematics.sampling import uniform_poses
from optcal.model import ParameterLayout, load_robot

from ..conftest import ROBOTS


@pytest.fixture(scope="module")
def ur5():
    return load_robot(ROBOTS / "ur5.yaml")


def _layout(robot, **kw):
    return ParameterLayout.for_robot(robot, **kw)


def test_paper_robot_position(paper_robot):
    res = identifiability(_layout(paper_robot), "position")
    assert res.rank == 19
    assert set(res.dropped) == {"d2", "theta5", "d5", "theta6", "alpha6"}
    assert len(res.kept) == 19 and set(res.kept) | set(res.dropped) == set(res.layout.names)
    assert res.qr_rank == res.rank
    assert set(res.zero_columns) == {"theta6", "alpha6"}
    assert res.reduced_layout.names == res.kept
    assert np.isfinite(res.condition_number) and res.condition_number > 1


def test_paper_robot_pose(paper_robot):
    res = identifiability(_layout(paper_robot), "pose")
    assert res.rank == 23
    assert res.dropped == ("d2",)
    assert res.combinations_file_units() == {"d3": {"d3": 1.0, "d2": 1.0}}


@pytest.mark.parametrize("measure, rank, dropped", [
    ("position", 18, {"d2", "d3", "d5", "theta5", "theta6", "alpha6"}),
    ("pose", 22, {"d2", "d3"}),
])
def test_ur5(ur5, measure, rank, dropped):
    res = identifiability(_layout(ur5), measure)
    assert res.rank == rank
    assert set(res.dropped) == dropped


def test_paper_eq42_combinations_in_file_units(paper_robot):
    """d3~ = d2 + d3, a5~ = a5 + d6 theta5, alpha5~ = alpha5 - d5/d6 (paper eq. 42), in mm/deg."""
    combos = identifiability(_layout(paper_robot), "position").combinations_file_units()
    d6 = paper_robot.joints[5].d
    assert set(combos) == {"d3", "a5", "alpha5"}
    assert combos["d3"] == pytest.approx({"d3": 1.0, "d2": 1.0}, rel=1e-10)
    assert combos["a5"] == pytest.approx({"a5": 1.0, "theta5": d6 * math.pi / 180}, rel=1e-9)
    assert combos["alpha5"] == pytest.approx({"alpha5": 1.0, "d5": -(1 / d6) * (180 / math.pi)}, rel=1e-9)
    assert list(combos["a5"])[0] == "a5"  # own coefficient first


@pytest.mark.parametrize("measure", ["position", "pose"])
def test_null_space_holds_at_other_poses(paper_robot, measure):
    """The null space found on one pose set annihilates the Jacobian at fresh poses."""
    layout = _layout(paper_robot)
    res = identifiability(layout, measure, n_poses=60, seed=3)
    Q = uniform_poses(paper_robot, 80, seed=11)
    J = kinematics_for(layout).identification_jacobian(Q, layout, measure)
    assert res.null_space.shape == (layout.n, layout.n - res.rank)
    col = np.linalg.norm(J, axis=0).max()
    assert np.abs(J @ res.null_space).max() < 1e-9 * col
    # the reduced Jacobian has full column rank at these poses as well
    kept = layout.indices(res.kept)
    Js = scaled_jacobian(J, layout, measure)[:, kept]
    s = np.linalg.svd(Js, compute_uv=False)
    assert s[-1] / s[0] > 1e-6


def test_combination_reproduces_the_measurement_change(paper_robot):
    """J dp == J_kept (combination @ dp) for arbitrary errors dp."""
    layout = _layout(paper_robot)
    res = identifiability(layout, "position")
    Q = uniform_poses(paper_robot, 30, seed=5)
    J = kinematics_for(layout).identification_jacobian(Q, layout, "position")
    rng = np.random.default_rng(0)
    dp = rng.normal(size=layout.n) * np.where(layout.angle_mask, 1e-3, 0.5)
    kept = layout.indices(res.kept)
    np.testing.assert_allclose(J[:, kept] @ (res.combination @ dp), J @ dp, atol=1e-9)
    # row k of the combination has 1 in its own column and 0 in the other kept columns
    np.testing.assert_array_equal(res.combination[:, kept], np.eye(res.rank))


def test_singular_value_margin_documented(paper_robot):
    """DEFAULT_RTOL sits many orders of magnitude from both sides (module docstring)."""
    res = identifiability(_layout(paper_robot), "position")
    rel = res.singular_values / res.singular_values[0]
    assert rel[res.rank - 1] > 1e4 * DEFAULT_RTOL
    assert rel[res.rank] < 1e-4 * DEFAULT_RTOL
    assert res.gap > 1e8
    assert res.tol == pytest.approx(DEFAULT_RTOL * res.singular_values[0])


def test_units_do_not_change_the_choice(paper_robot):
    """The same robot in metres gives the same kept set and the combination in metres."""
    joints = tuple(dataclasses.replace(j, d=j.d / 1000, a=j.a / 1000) for j in paper_robot.joints)
    metres = paper_robot.replace(joints=joints, length_unit="m")
    mm = identifiability(_layout(paper_robot), "position")
    m = identifiability(_layout(metres), "position")
    assert m.kept == mm.kept
    assert m.combinations_file_units()["a5"]["theta5"] == pytest.approx(0.085 * math.pi / 180, rel=1e-9)


def test_preference_order_and_override(paper_robot):
    layout = _layout(paper_robot)
    order = [layout.names[k] for k in preference_order(layout)]
    assert order[:4] == ["a6", "alpha6", "d6", "theta6"]
    assert order[-4:] == ["a1", "alpha1", "d1", "theta1"]
    res = identifiability(layout, "pose", prefer=["d2"])
    assert res.dropped == ("d3",)
    assert res.combinations_file_units() == {"d2": {"d2": 1.0, "d3": 1.0}}


def test_tool_and_base_frames_are_ranked_first(paper_robot):
    """Issue 11 item 3: a frame keeps what it shares with a joint (the frames are unknown
    anyway; joint 1 and the last joint stay near the nominal geometry)."""
    layout = _layout(paper_robot, base=True, tool=True)
    order = [layout.names[k] for k in preference_order(layout)]
    assert order[:12] == [f"tool_{f}" for f in ("x", "y", "z", "roll", "pitch", "yaw")] + \
        [f"base_{f}" for f in ("x", "y", "z", "roll", "pitch", "yaw")]
    assert order[-1] == "theta1"
    res = identifiability(layout, "pose")
    assert res.rank == 29
    # joint 6 is absorbed by the tool frame, d1/theta1 by base_z/base_yaw; d2 by d3 (eq. 42)
    assert {"d6", "theta6", "a6", "alpha6", "d1", "theta1", "d2"} == set(res.dropped)
    # --keep overrides: the joint parameters named first keep base_z/base_yaw out
    res = identifiability(layout, "pose", prefer=["d1", "theta1"])
    assert {"d6", "theta6", "a6", "alpha6", "base_z", "base_yaw", "d2"} == set(res.dropped)


# ---- bad input ----------------------------------------------------------------------------

def test_too_few_poses(paper_robot):
    with pytest.raises(ProblemError, match=r"too few poses for the rank: 7 poses x 3 position rows = 21 "
                                           r"equations < 24 parameters \(use at least 8 poses\)"):
        identifiability(_layout(paper_robot), "position", n_poses=7)


def test_joint_that_never_moves(paper_robot):
    joints = list(paper_robot.joints)
    joints[2] = dataclasses.replace(joints[2], limits=(0.5, 0.5))
    robot = paper_robot.replace(joints=tuple(joints))
    with pytest.raises(ProblemError) as err:
        identifiability(_layout(robot), "position")
    msg = str(err.value)
    assert "joint 3, field 'limits': the joint never moves (lo == hi == 28.6479 deg)" in msg
    assert "\n" not in msg


def test_every_parameter_fixed(paper_robot):
    with pytest.raises(ProblemError, match="every parameter is fixed; there is nothing to analyse"):
        identifiability(_layout(paper_robot, free=[]), "position")


def test_unknown_measure(paper_robot):
    with pytest.raises(ProblemError, match="measure 'orientation': expected 'position' or 'pose'"):
        identifiability(_layout(paper_robot), "orientation")


def test_zero_columns_are_redundant_not_errors(paper_robot):
    layout = _layout(paper_robot, free=["d1", "theta6", "alpha6"])
    res = identifiability(layout, "position")
    assert res.kept == ("d1",) and res.dropped == ("theta6", "alpha6")
    assert any(n.startswith("alpha6: no effect on the position measurement") for n in res.notes)


def test_locked_joint_in_given_poses_is_noted(paper_robot):
    Q = uniform_poses(paper_robot, 50, seed=2)
    Q[:, 3] = 0.1
    res = identifiability(_layout(paper_robot), "pose", Q=Q)
    assert any("joint 4 does not move in the poses" in n for n in res.notes)
