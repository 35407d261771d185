"""Covariance of every formulation's estimator and the predicted position covariance (issue 21 items 1-2)."""
from __future__ import annotations

import numpy as np
import pytest

from optcal.data.measurements import MeasurementSet
from optcal.kinematics import kinematics_for
from optcal.kinematics.sampling import uniform_poses
from optcal.model import ParameterLayout
from optcal.problem import CalibrationProblem, Formulation, NoiseModel
from optcal.problem.model_error import estimate_model_error, loo_position_errors, nees
from optcal.problem.uncertainty import correlations, parameter_uncertainty
from optcal.solvers import get_solver
from optcal.problem.crossval import kfold_splits

SIGMA = 0.05  # mm, position noise of the simulated data


def _truth(robot, frames=False, seed=1):
    layout = ParameterLayout.for_robot(robot, base=frames, tool=frames)
    rng = np.random.default_rng(seed)
    dp = rng.normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.3)
    return layout, dp


def _measure(layout, dp, m, seed):
    Q = uniform_poses(layout.robot, m, seed=seed)
    P = kinematics_for(layout).positions(Q, layout.expand(dp))
    return Q, P


def _solve(problem, x0=None):
    solver = "clarabel" if problem.kind == "bounded" else "gauss-newton"
    return get_solver(solver).solve(problem, {} if x0 is None else {"x0": x0})


FORMULATIONS = {"reduced": Formulation("reduced"), "regularized": Formulation("regularized", lam=30.0)}


@pytest.mark.parametrize("kind", sorted(FORMULATIONS))
def test_covariance_matches_the_monte_carlo_spread(paper_robot, kind):
    """200 noisy repetitions of the same poses: the spread of the estimates is the predicted
    covariance (stated noise, so each prediction is the same), parameter by parameter and as a
    whole (whitened by the prediction, the empirical covariance is ~ I)."""
    layout, dp = _truth(paper_robot)
    Q, P = _measure(layout, dp, 30, seed=2)
    rng = np.random.default_rng(5)
    noise = NoiseModel(position=SIGMA)
    problem = CalibrationProblem(layout, MeasurementSet(Q, P), "position", FORMULATIONS[kind], backend="numpy",
                                 noise=noise)
    x_true = _solve(problem).x
    predicted = parameter_uncertainty(problem, x_true).cov
    xs = []
    for _ in range(200):
        trial = CalibrationProblem(layout, MeasurementSet(Q, P + rng.normal(0, SIGMA, P.shape)), "position",
                                   FORMULATIONS[kind], backend="numpy", noise=noise, analysis=problem.analysis)
        xs.append(_solve(trial, x_true).x)
    emp = np.cov(np.array(xs).T)
    # the determined subspace (regularized: a parameter without effect stays at 0, variance 0)
    w, V = np.linalg.eigh(predicted)
    keep = w > 1e-9 * w[-1]
    assert np.allclose(V[:, ~keep].T @ emp @ V[:, ~keep], 0.0, atol=1e-9 * w[-1])
    var = np.diag(predicted) > 1e-9 * w[-1]
    ratio = np.sqrt(np.diag(emp)[var] / np.diag(predicted)[var])
    assert np.all((ratio > 0.8) & (ratio < 1.2)), ratio  # std of a 200-sample std: 5 %
    assert abs(np.mean(ratio) - 1.0) < 0.05
    W = V[:, keep] / np.sqrt(w[keep])
    ev = np.linalg.eigvalsh(W.T @ emp @ W)
    assert 0.4 < ev[0] and ev[-1] < 1.8  # Wishart(200, k) / 200 spread of the eigenvalues


def test_full_formulation_covariance_is_the_reduced_one_on_the_identifiable_subspace(paper_robot):
    layout, dp = _truth(paper_robot)
    Q, P = _measure(layout, dp, 40, seed=3)
    ms = MeasurementSet(Q, P + np.random.default_rng(0).normal(0, SIGMA, P.shape))
    out = {}
    for kind in ("reduced", "full", "constrained"):
        problem = CalibrationProblem(layout, ms, "position", kind, backend="numpy")
        result = _solve(problem)
        out[kind] = (problem, result)
    full_p, full = out["full"]
    unc = full.uncertainty
    assert unc.rank == full_p.analysis.rank < layout.n
    assert np.isfinite(full.condition_number) and full.condition_number < 1e4
    assert len(unc.not_determined) == layout.n - unc.rank and all(unc.not_determined)
    assert np.all(np.isfinite(unc.cov))
    for kind in ("full", "constrained"):
        std, ref = out[kind][1].std, out["reduced"][1].std
        assert set(std) == set(ref)
        for name in ref:
            assert std[name] == pytest.approx(ref[name], rel=1e-2), (kind, name)  # other solution point
    doc = full.to_json()
    assert doc["condition_number"] is not None and doc["uncertainty"]["rank"] == unc.rank
    assert doc["uncertainty"]["not_determined"] == list(unc.not_determined)


def test_correlations_are_listed_by_name(paper_robot):
    cov = np.array([[1.0, 0.95, 0.0], [0.95, 1.0, -0.2], [0.0, -0.2, 4.0]])
    assert correlations(["a", "b", "c"], cov) == [("a", "b", pytest.approx(0.95))]
    layout, dp = _truth(paper_robot)
    Q, P = _measure(layout, dp, 40, seed=1)
    result = _solve(CalibrationProblem(layout, MeasurementSet(Q, P + 0.01), "position", backend="numpy"))
    pairs = result.to_json()["uncertainty"]["correlations"]
    names, C = result.combination_covariance()
    assert pairs and all(abs(p["r"]) > 0.9 for p in pairs)
    i, j = names.index(pairs[0]["a"]), names.index(pairs[0]["b"])
    assert pairs[0]["r"] == pytest.approx(C[i, j] / np.sqrt(C[i, i] * C[j, j]))


def test_bounded_holds_active_bounds_fixed(paper_robot):
    layout, dp = _truth(paper_robot)
    Q, P = _measure(layout, dp, 40, seed=4)
    problem = CalibrationProblem(layout, MeasurementSet(Q, P), "position", Formulation("bounded", bounds=0.1),
                                 backend="numpy")
    result = _solve(problem)
    unc = result.uncertainty
    assert unc.fixed and "active bound" in unc.method
    for name in unc.fixed:
        k = problem.variable_layout.index(name)
        assert unc.cov[k, k] == 0.0 and np.all(unc.cov[k] == 0.0)
    assert np.all(np.isfinite(list(result.std.values())))


def test_predicted_covariance_matches_a_finite_difference_propagation(paper_robot):
    """``J_p Cov J_p^T + noise + tau^2 I`` with ``J_p`` from central differences of the model's
    positions (base and tool frames calibrated)."""
    layout, dp = _truth(paper_robot, frames=True)
    Q, P = _measure(layout, dp, 40, seed=6)
    problem = CalibrationProblem(layout, MeasurementSet(Q, P + np.random.default_rng(1).normal(0, SIGMA, P.shape)),
                                 "position", backend="numpy")
    result = _solve(problem)
    Qn = uniform_poses(paper_robot, 5, seed=9)
    h = 1e-6
    Jfd = np.stack([(problem.predict_positions(result.x + h * e, Qn) - problem.predict_positions(result.x - h * e, Qn))
                    / (2 * h) for e in np.eye(problem.n_x)], axis=-1)
    unc = result.uncertainty
    d = unc.residual_dof  # estimated noise: the predictive covariance is d / (d - 2) times the plug-in one
    assert d == pytest.approx(problem.n_data - unc.rank, rel=1e-6) and unc.scale_factor == pytest.approx(d / (d - 2))
    expected = Jfd @ unc.cov @ Jfd.transpose(0, 2, 1) * d / (d - 2)
    part = result.predicted_position_covariance(Qn, model_error=0.0, noise=False)
    assert part.shape == (5, 3, 3)
    assert np.allclose(part, expected, rtol=1e-4, atol=1e-6 * np.abs(expected).max())
    got = result.predicted_position_covariance(Qn)
    plug_in = part / unc.scale_factor + unc.position_noise + unc.model_error ** 2 * np.eye(3)
    assert np.allclose(got, plug_in * unc.scale_factor, rtol=1e-12)
    assert np.allclose(unc.position_noise, unc.sigma["position"] ** 2 * np.eye(3))


def test_plain_prediction_is_calibrated_on_simulated_held_out_data(paper_robot):
    """Known noise, exact model: by 5-fold cross-validation the held-out errors fall inside the
    predicted 95 % ellipsoids about 95 % of the time, mean e^T C^-1 e / 3 near 1, and the
    leave-one-out model error is ~0."""
    layout, dp = _truth(paper_robot, frames=True)
    Q, P = _measure(layout, dp, 200, seed=7)
    ms = MeasurementSet(Q, P + np.random.default_rng(2).normal(0, SIGMA, P.shape))
    z, taus = [], []
    for s in kfold_splits(ms.n_poses, 5, seed=0):
        problem = CalibrationProblem(layout, ms.subset(s.train), "position", backend="numpy")
        result = _solve(problem)
        e = problem.predict_positions(result.x, Q[s.test]) - ms.positions[s.test]
        z.append(nees(e, result.predicted_position_covariance(Q[s.test], model_error=0.0)))
        taus.append(result.uncertainty.model_error)
        e_loo, c_loo = loo_position_errors(problem, result.x, result.uncertainty)
        assert estimate_model_error(e_loo, c_loo) == result.uncertainty.model_error
    z = np.concatenate(z)
    assert 0.90 <= np.mean(z <= 7.815) <= 0.98
    assert 0.85 < np.mean(z) / 3 < 1.15
    assert max(taus) < 0.3 * SIGMA


def test_solver_jacobian_and_sampled_leave_one_out_agree_with_the_full_passes(paper_robot, monkeypatch):
    """The covariance from the solver's compressed Jacobian equals the blockwise pass; the
    leave-one-out rows of a sampled problem are the whole problem's rows at those poses."""
    import optcal.problem.model_error as me
    from optcal.problem.reduction import compressed_data

    layout, dp = _truth(paper_robot, frames=True)
    Q, P = _measure(layout, dp, 400, seed=8)  # 1200 rows: the compressed [R; 0] pair
    problem = CalibrationProblem(layout, MeasurementSet(Q, P + np.random.default_rng(3).normal(0, SIGMA, P.shape)),
                                 "position", backend="numpy")
    x = _solve(problem).x
    unc = parameter_uncertainty(problem, x)
    fast = parameter_uncertainty(problem, x, compressed_data(problem, x)[1])
    assert np.allclose(fast.cov, unc.cov, rtol=1e-8, atol=1e-14 * np.abs(unc.cov).max())
    e_all, c_all = loo_position_errors(problem, x, unc)
    monkeypatch.setattr(me, "LOO_POSES", 50)
    e_sub, c_sub = loo_position_errors(problem, x, unc)
    idx = np.unique(np.linspace(0, 399, 50).round().astype(int))
    assert np.allclose(e_sub, e_all[idx], atol=1e-12) and np.allclose(c_sub, c_all[idx], rtol=1e-9)
