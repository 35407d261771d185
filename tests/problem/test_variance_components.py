"""Variance-component estimation (issue 11 item 6): redundancy numbers and the fixed point."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from optcal.data.measurements import MeasurementSet
from optcal.kinematics import kinematics_for
from optcal.kinematics.sampling import uniform_poses
from optcal.model import ParameterLayout
from optcal.problem import CalibrationProblem, NoiseModel, solve_weighted
from optcal.problem.variance_components import group_variances
from optcal.solvers import get_solver


def _pose_data(robot, sp, sr, m=120, seed=3):
    layout = ParameterLayout.for_robot(robot)
    rng = np.random.default_rng(seed)
    Q = uniform_poses(robot, m, seed=seed)
    dp = rng.normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.3)
    T = kinematics_for(layout).fk(Q, layout.expand(dp))
    R = T[:, :3, :3] @ Rotation.from_rotvec(rng.normal(0, sr, (m, 3))).as_matrix()
    return layout, MeasurementSet(Q, T[:, :3, 3] + rng.normal(0, sp, (m, 3)), R)


def _solve(problem, x0):
    return get_solver("gauss-newton").solve(problem, None if x0 is None else {"x0": x0})


def test_redundancy_numbers_sum_to_the_degrees_of_freedom(paper_robot):
    layout, ms = _pose_data(paper_robot, 0.05, 1e-4)
    for ell in (10.0, 1000.0):
        problem = CalibrationProblem(layout, ms, "pose", "reduced", rotation_scale=ell)
        res = _solve(problem, None)
        s_p2, s_r2, R_p, R_r = group_variances(problem, res.x)
        assert R_p + R_r == pytest.approx(problem.n_data - problem.analysis.rank, abs=1e-8)
        # independent: the residual sum of squares equals the sum of the group estimates' parts
        r = problem.data_residual(res.x)
        assert s_p2 * R_p + s_r2 * R_r == pytest.approx(float(r @ r), rel=1e-10)


@pytest.mark.parametrize("start", [1.0, 1e4])
def test_fixed_point_is_independent_of_the_start_weight(paper_robot, start):
    sp, sr = 0.05, 1e-4  # ratio 500 mm/rad
    layout, ms = _pose_data(paper_robot, sp, sr)
    problem = CalibrationProblem(layout, ms, "pose", "reduced", rotation_scale=start)
    result, final, vc = solve_weighted(problem, _solve)
    assert vc.source == "estimated" and vc.converged
    assert final.rotation_scale == pytest.approx(sp / sr, rel=0.15)
    assert vc.sigma_position == pytest.approx(sp, rel=0.1) and vc.sigma_rotation == pytest.approx(sr, rel=0.1)


def test_a_stated_sigma_is_held_and_the_other_estimated(paper_robot):
    sp, sr = 0.05, 1e-4
    layout, ms = _pose_data(paper_robot, sp, sr)
    problem = CalibrationProblem(layout, ms, "pose", "reduced", noise=NoiseModel(rotation=sr))
    _, final, vc = solve_weighted(problem, _solve)
    assert vc.sigma_rotation == sr
    assert vc.sigma_position == pytest.approx(sp, rel=0.1)
    assert final.rotation_scale == pytest.approx(vc.sigma_position / sr, rel=2e-3)
