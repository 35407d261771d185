"""A regularized fit's predicted error holds its shrinkage bias (issue 21 items 1-2).

Simulated truth drawn from the prior the penalty states (lengths 0.3 mm, angles 1 mrad, ``lam =
sigma^2``), 6 poses of the paper robot (fewer rows than parameters: the prior decides the weakly
determined directions): the true position errors at new poses lie inside the predicted 95 %
ellipsoid at the nominal rate when the prediction propagates the mean squared error
``Cov + E[b b^T]``, and the sandwich alone (the spread without the bias) under-covers.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from optcal.data.measurements import MeasurementSet
from optcal.kinematics import kinematics_for
from optcal.kinematics.sampling import uniform_poses
from optcal.model import ParameterLayout
from optcal.problem import CalibrationProblem, Formulation, NoiseModel
from optcal.problem.model_error import CHI2_3_95, nees
from optcal.problem.uncertainty import parameter_uncertainty, predicted_position_covariance, predictor
from optcal.solvers import get_solver

SIGMA = 0.05  # mm
TOLERANCE = {"length": 0.3, "angle": 1e-3}


def _prior_problem(robot, Q, P):
    layout = ParameterLayout.for_robot(robot, base=False, tool=False)
    tol = np.where(layout.angle_mask, TOLERANCE["angle"], TOLERANCE["length"])
    f = Formulation("regularized", lam=SIGMA ** 2, scaling={n: 1.0 / t for n, t in zip(layout.names, tol)})
    return CalibrationProblem(layout, MeasurementSet(Q, P), "position", f, backend="numpy",
                              noise=NoiseModel(position=SIGMA)), tol


def test_bias_term_is_the_posterior_covariance_and_covers_at_the_nominal_rate(paper_robot):
    layout = ParameterLayout.for_robot(paper_robot, base=False, tool=False)
    kin = kinematics_for(layout)
    rng = np.random.default_rng(0)
    Qv = uniform_poses(paper_robot, 20, seed=99)
    z_mse, z_spread = [], []
    for trial in range(30):
        Q = uniform_poses(paper_robot, 6, seed=100 + trial)
        _, tol = _prior_problem(paper_robot, Q, np.zeros((6, 3)))
        dp = rng.normal(0.0, 1.0, layout.n) * tol
        problem, _ = _prior_problem(paper_robot, Q, kin.positions(Q, layout.expand(dp)) + rng.normal(0, SIGMA, (6, 3)))
        x = get_solver("gauss-newton").solve(problem, {}).x
        unc = parameter_uncertainty(problem, x)
        if trial == 0:  # one noise group: Cov + E[b b^T] = sigma^2 H^-1 (H^-1 = diag(inv) on the basis)
            T = unc.basis
            assert np.allclose(unc.basis_covariance + unc.basis_bias_covariance, SIGMA ** 2 * np.diag(unc.inverse_hessian),
                               rtol=1e-8, atol=1e-12 * SIGMA ** 2 * unc.inverse_hessian.max())
            assert np.allclose(T.T @ T, np.eye(T.shape[1]))
            assert np.trace(unc.bias_cov) > np.trace(unc.cov)  # the prior, not the data, decides most directions
        pred = predictor(problem, x)
        e = problem.predict_positions(x, Qv) - kin.positions(Qv, layout.expand(dp))
        z_mse.append(nees(e, predicted_position_covariance(pred, unc, Qv, 0.0, noise=False)))
        spread = dataclasses.replace(unc, bias_cov=np.zeros_like(unc.bias_cov))
        z_spread.append(nees(e, predicted_position_covariance(pred, spread, Qv, 0.0, noise=False)))
    z_mse, z_spread = np.concatenate(z_mse), np.concatenate(z_spread)
    assert 0.90 <= np.mean(z_mse <= CHI2_3_95) <= 0.98
    assert 0.75 < np.mean(z_mse) / 3 < 1.25
    assert np.mean(z_spread <= CHI2_3_95) < 0.88 and np.mean(z_spread) / 3 > 1.3


def test_unbiased_formulations_have_no_bias_term(paper_robot):
    Q = uniform_poses(paper_robot, 10, seed=3)
    layout = ParameterLayout.for_robot(paper_robot, base=False, tool=False)
    P = kinematics_for(layout).positions(Q, layout.expand(np.zeros(layout.n)))
    problem = CalibrationProblem(layout, MeasurementSet(Q, P + 0.01), "position", "reduced", backend="numpy")
    unc = parameter_uncertainty(problem, get_solver("gauss-newton").solve(problem, {}).x)
    assert not np.any(unc.bias_cov) and np.array_equal(unc.mse, unc.cov)


def test_bounded_fit_holds_only_variables_at_a_finite_bound(paper_robot):
    """Unbounded variables (the frames: infinite bounds) are never at an active bound; the joint
    errors pushed to their bound are held fixed, the frames keep their variance (they were all
    counted at a bound before, and the predictions lacked their uncertainty)."""
    layout = ParameterLayout.for_robot(paper_robot, base=True, tool=True)
    dp = np.random.default_rng(1).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.3)
    Q = uniform_poses(paper_robot, 40, seed=4)
    P = kinematics_for(layout).positions(Q, layout.expand(dp))
    bounds = {n: 0.1 for n, f in zip(layout.names, layout.frame_mask) if not f}
    problem = CalibrationProblem(layout, MeasurementSet(Q, P + np.random.default_rng(2).normal(0, SIGMA, P.shape)),
                                 "position", Formulation("bounded", bounds=bounds), backend="numpy")
    unc = get_solver("clarabel").solve(problem, {}).uncertainty
    frames = [n for n, f in zip(problem.variable_layout.names, problem.variable_layout.frame_mask) if f]
    assert unc.fixed and not set(unc.fixed) & set(frames)
    k = [problem.variable_layout.index(n) for n in frames]
    assert np.sum(np.diag(unc.cov)[k] > 0) >= 9  # all but the tool orientation, which positions do not see
