"""Numerical safety (issue 7 item 3): degenerate data is reported with the reason."""
from __future__ import annotations

import re

import numpy as np
import pytest

from optcal.data.measurements import simulate_measurements
from optcal.errors import DataError
from optcal.kinematics.sampling import uniform_poses
from optcal.model import ParameterLayout
from optcal.problem import CalibrationProblem
from optcal.problem.diagnostics import check_units, diagnose

from ..conftest import ROBOTS


def _problem(robot, Q, scale=1.0):
    layout = ParameterLayout.for_robot(robot)
    ms = simulate_measurements(layout, Q, np.zeros(layout.n), rotations=False)
    if scale != 1.0:
        ms = type(ms)(ms.q, ms.positions * scale, source="scaled.csv")
    return CalibrationProblem(layout, ms, "position", "reduced")


def test_spread_poses_have_no_diagnostics(paper_robot):
    problem = _problem(paper_robot, uniform_poses(paper_robot, 60, seed=0))
    check_units(problem)
    assert diagnose(problem) == []


def test_clustered_poses(paper_robot):
    q0 = uniform_poses(paper_robot, 1, seed=1)
    Q = q0 + np.random.default_rng(0).normal(0, 1e-4, (40, 6))
    notes = diagnose(_problem(paper_robot, Q))
    assert any("near one configuration" in n for n in notes)
    assert any("condition number" in n for n in notes)
    assert any(n.startswith("the data determine") for n in notes)


def test_joint_that_never_moves(paper_robot):
    Q = uniform_poses(paper_robot, 40, seed=2)
    Q[:, 3] = 0.3
    notes = diagnose(_problem(paper_robot, Q))
    assert any("joint(s) 4 never move" in n for n in notes)
    rank_note = next(n for n in notes if n.startswith("the data determine"))
    assert "of the 19 identifiable" in rank_note and "theta3" in rank_note


@pytest.mark.parametrize("scale,shown", [(1e-3, "0.001"), (1e3, "1e+03")])
def test_unit_mix_up_is_an_error(paper_robot, scale, shown):
    problem = _problem(paper_robot, uniform_poses(paper_robot, 30, seed=3), scale)
    with pytest.raises(DataError, match=re.escape(f"measured positions are {shown} times the model's")):
        check_units(problem)


def test_far_measurement_frame_is_not_a_unit_mix_up():
    """A tracker 20 m from a UR5 (base frame calibrated): distances differ 30x, spreads do not."""

    from optcal.model import load_robot

    robot = load_robot(ROBOTS / "ur5.yaml")
    layout = ParameterLayout.for_robot(robot, base=True)
    dp = np.zeros(layout.n)
    dp[layout.index("base_x")], dp[layout.index("base_yaw")] = 20.0, 1.0
    ms = simulate_measurements(layout, uniform_poses(robot, 30, seed=0), dp, rotations=False)
    check_units(CalibrationProblem(layout, ms, "position", "reduced"))


FORMULATIONS = {"full": "full", "reduced": "reduced", "constrained": "constrained",
                "regularized": {"kind": "regularized", "lam": 1e-3},
                "bounded": {"kind": "bounded", "bounds": 1.0}}


@pytest.mark.parametrize("kind", list(FORMULATIONS))
def test_rank_and_condition_diagnostics_on_every_formulation(paper_robot, kind):
    """Issue 11 item 5b: the rank warning names the redundant parameters wherever they are
    variables; the condition-number warning of clustered poses fires on every formulation."""
    from optcal.problem import Formulation

    spec = FORMULATIONS[kind]
    f = Formulation(spec) if isinstance(spec, str) else Formulation(**spec)
    layout = ParameterLayout.for_robot(paper_robot)
    ms = simulate_measurements(layout, uniform_poses(paper_robot, 60, seed=0), np.zeros(layout.n), rotations=False)
    notes = diagnose(CalibrationProblem(layout, ms, "position", f))
    rank_notes = [n for n in notes if n.startswith(f"formulation {kind}: rank 19 of 24")]
    if kind in ("full", "regularized", "bounded"):
        assert len(rank_notes) == 1 and all(n in rank_notes[0] for n in ("d2", "theta5", "d5", "theta6", "alpha6")), notes
    else:
        assert notes == [], notes  # reduced and the default constrained are full rank
    Q = uniform_poses(paper_robot, 1, seed=1) + np.random.default_rng(0).normal(0, 1e-4, (40, 6))
    ms = simulate_measurements(layout, Q, np.zeros(layout.n), rotations=False)
    notes = diagnose(CalibrationProblem(layout, ms, "position", f))
    assert any("condition number" in n and "exceeds 1e+06" in n for n in notes), notes
