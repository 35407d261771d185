"""Numerical safety (issue 7 item 3): degenerate data is reported with the reason."""
from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from optcal.data.simulation import simulate_measurements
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


def test_full_warning_says_what_the_minimum_norm_steps_do(paper_robot):
    """The full-formulation warning described gauss-newton as keeping the redundant parameters
    at 0, while its minimum-norm steps share each combination among its members (paper Table 4:
    d2 = d3): the text must match what the solver returns."""
    from optcal.problem import Formulation
    from optcal.solvers import get_solver

    layout = ParameterLayout.for_robot(paper_robot)
    dp = np.zeros(layout.n)
    dp[layout.index("d2")], dp[layout.index("d3")] = 0.15, 0.47
    ms = simulate_measurements(layout, uniform_poses(paper_robot, 60, seed=0), dp, rotations=False)
    problem = CalibrationProblem(layout, ms, "position", Formulation("full"))
    result = get_solver("gauss-newton").solve(problem)
    d2, d3 = result.parameters["d2"], result.parameters["d3"]
    assert d2 == pytest.approx(0.31, abs=1e-6) and d3 == pytest.approx(0.31, abs=1e-6)
    (note,) = [n for n in diagnose(problem) if n.startswith("formulation full")]
    assert "keep them at 0" not in note and "shared among its members" in note


@pytest.mark.parametrize("base,tool", [(False, True), (True, True)])
def test_unit_mix_up_is_an_error_with_a_calibrated_tool(base, tool):
    """mm data for a robot file in m with the tool calibrated: the closed-form start fitted a
    120 m tool offset, the model's spread at the start matched the data, and the fit converged
    with a2 = -612 m (one implausibility warning). The check now compares with the file's model.
    A real tool offset (0.2 m on a UR5) and a far frame stay no false alarm."""
    from pathlib import Path

    from optcal.model import load_robot

    robot = load_robot(Path(__file__).resolve().parents[2] / "yaml_robots" / "ur5.yaml")
    layout = ParameterLayout.for_robot(robot, base=base, tool=tool)
    dp = np.zeros(layout.n)
    dp[layout.index("tool_z")], dp[layout.index("tool_x")] = 0.2, 0.05
    if base:
        dp[layout.index("base_x")], dp[layout.index("base_yaw")] = 3.0, 2.0
    ms = simulate_measurements(layout, uniform_poses(robot, 30, seed=4), dp, rotations=False)
    check_units(CalibrationProblem(layout, ms, "position", "reduced"))  # metres: no error
    mm = dataclasses.replace(ms, positions=ms.positions * 1000.0)
    with pytest.raises(DataError, match="measured positions are .* times the model's"):
        check_units(CalibrationProblem(layout, mm, "position", "reduced"))
