"""Heavy tails carried from the fit to a held-out prediction (issue 21 item 2): the degrees of
freedom ``Uncertainty.tail_dof`` estimated with the model error from the same leave-one-out errors,
and the 95 % radius :meth:`HeldOutPrediction.summary` counts with (simulated position data)."""
from __future__ import annotations

import numpy as np
import pytest

from optcal.data.measurements import MeasurementSet
from optcal.kinematics import kinematics_for
from optcal.kinematics.sampling import uniform_poses
from optcal.model import ParameterLayout
from optcal.problem import CalibrationProblem
from optcal.problem.model_error import (CHI2_3_95, ellipsoid_radius, estimate_model_error, estimate_tail_dof,
                                        loo_position_errors)
from optcal.problem.prediction import HeldOutPrediction, held_out_prediction
from optcal.solvers import get_solver

SIGMA = 0.05  # mm


def _measure(layout, dp, m, seed, nu):
    """``m`` poses with position noise of standard deviation SIGMA, Student t with ``nu`` degrees of
    freedom per pose (``inf``: Gaussian)."""
    Q = uniform_poses(layout.robot, m, seed=seed)
    P = kinematics_for(layout).positions(Q, layout.expand(dp))
    rng = np.random.default_rng(seed + 100)
    noise = rng.normal(0, SIGMA, P.shape)
    if np.isfinite(nu):
        noise *= np.sqrt((nu - 2.0) / rng.chisquare(nu, (m, 1)))
    return MeasurementSet(Q, P + noise)


def _fit_and_predict(paper_robot, nu, seed):
    layout = ParameterLayout.for_robot(paper_robot, base=True, tool=True)
    dp = np.random.default_rng(1).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.3)
    problem = CalibrationProblem(layout, _measure(layout, dp, 120, seed, nu), "position", backend="numpy")
    result = get_solver("gauss-newton").solve(problem, {})
    return problem, result, held_out_prediction(result, problem, _measure(layout, dp, 400, seed + 50, nu))


def test_gaussian_errors_keep_the_chi_square_radius(paper_robot):
    problem, result, pred = _fit_and_predict(paper_robot, np.inf, seed=0)
    unc = result.uncertainty
    loo = loo_position_errors(problem, result.x, unc)
    assert unc.tail_dof == estimate_tail_dof(*loo, estimate_model_error(*loo)) == np.inf
    s = pred.summary()
    # 360 rows: the estimated scale's degrees of freedom widen the chi-square radius a little
    assert s["scale_dof"] == unc.scale_dof == pytest.approx(problem.n_data - unc.rank, rel=1e-6)
    assert s["tail_dof"] is None and s["radius_95"] == ellipsoid_radius(np.inf, scale_dof=unc.scale_dof)
    assert CHI2_3_95 < s["radius_95"] < CHI2_3_95 + 0.05
    assert s["inside_95"] == int(np.sum(pred.nees <= s["radius_95"])) and 0.92 <= s["coverage"] <= 0.98
    assert unc.to_dict(problem.layout.robot)["tail_dof"] is None
    for seed in range(1, 6):  # other Gaussian samples: the Gaussian, or a t indistinguishable from it
        nu = _fit_and_predict(paper_robot, np.inf, seed)[1].uncertainty.tail_dof
        assert nu > 15.0 and ellipsoid_radius(nu) < 8.5


def test_heavy_tailed_errors_widen_the_ellipsoid_and_restore_the_coverage(paper_robot):
    problem, result, pred = _fit_and_predict(paper_robot, 4.0, seed=2)
    nu = result.uncertainty.tail_dof
    assert 3.0 < nu < 8.0 and result.uncertainty.to_dict(problem.layout.robot)["tail_dof"] == nu
    s, z = pred.summary(), pred.nees
    assert s["tail_dof"] == nu and s["radius_95"] == ellipsoid_radius(nu, scale_dof=s["scale_dof"]) > 9.0
    assert s["radius_95"] > ellipsoid_radius(nu)
    assert s["inside_95"] == int(np.sum(z <= s["radius_95"])) > int(np.sum(z <= CHI2_3_95))
    assert 0.93 <= s["coverage"] <= 0.97 and np.mean(z <= CHI2_3_95) < 0.93


def test_summary_of_a_prediction_without_tails_is_gaussian():
    e = np.array([[1.0, 0.0, 0.0], [0.0, 3.0, 0.0]])
    pred = HeldOutPrediction(e, np.tile(np.eye(3), (2, 1, 1)))
    assert pred.summary() == {"n": 2, "inside_95": 1, "coverage": 0.5, "mean_nees_per_dof": 10.0 / 6.0,
                              "radius_95": CHI2_3_95, "tail_dof": None, "scale_dof": None}
    wide = HeldOutPrediction(e, np.tile(np.eye(3), (2, 1, 1)), tail_dof=5.0).summary()
    assert wide["radius_95"] > 9.0 and wide["inside_95"] == 2 and wide["tail_dof"] == 5.0
