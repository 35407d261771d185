"""Campaign covariance against a Monte Carlo spread; coverage on held-out MUKCa placements."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from optcal.kinematics import kinematics_for
from optcal.measures.consistency import pivot_consistency
from optcal.model.robot_file import load_robot
from optcal.study.campaign_coverage import deviation_error_forms, placements, study_coverage
from optcal.study.campaign_file import parse_campaign_study
from optcal.measures.campaign import load_campaign
from optcal.measures.fit import fit_campaign
from optcal.measures.problem import CampaignProblem
from optcal.measures.simulate import simulate_campaign
from optcal.model.layout import ParameterLayout

ROOT = Path(__file__).resolve().parents[2]
RECIPES = [{"type": "pivot", "point": "s0", "rows": 10}, {"type": "pivot", "point": "s1", "rows": 10},
           {"type": "distance", "between": ["s0", "s1"], "sigma": 1e-2}]
TRIALS = 150


def _seat_noise(kin, p, Q, n, h=1e-7):
    """Joints ``Q + dQ`` ``(M, N)`` putting the tool point at ``p(Q) + n`` (to second order in ``n``):
    ``dQ = J_q^+ n`` with the joint Jacobian ``J_q`` by central differences."""
    out = Q.copy()
    for i, q in enumerate(Q):
        J = np.stack([(kin.positions((q + h * e)[None], p)[0] - kin.positions((q - h * e)[None], p)[0]) / (2 * h)
                      for e in np.eye(len(q))], axis=1)
        out[i] = q + np.linalg.pinv(J) @ n[i]
    return out


@pytest.fixture(scope="module")
def monte_carlo(paper_robot, tmp_path_factory):
    layout = ParameterLayout.for_robot(paper_robot, base=False, tool=False)
    rng = np.random.default_rng(5)
    dp = rng.normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.5)
    path, _ = simulate_campaign(layout, dp, RECIPES, tmp_path_factory.mktemp("mc"), seed=2)
    sigma = 1e-4 * paper_robot.characteristic_length()  # the pivot blocks' stated sigma (simulate's default)
    kin, p_true = kinematics_for(layout), layout.expand(dp)
    xs, stds = [], []
    for _ in range(TRIALS):
        camp = load_campaign(path, paper_robot)
        for b in camp.blocks:
            if b.type.name == "pivot":
                b.Q[:] = _seat_noise(kin, p_true, b.Q, sigma * rng.normal(size=(len(b.Q), 3)))
            else:
                b.Y[:, 0] += 1e-2 * rng.normal()
        res = fit_campaign(CampaignProblem(layout, camp))
        assert res.converged
        xs.append(res.x)
        stds.append(np.sqrt(np.diag(res.uncertainty.cov)))
    return np.array(xs), np.array(stds), res


def test_campaign_std_matches_the_monte_carlo_spread(monte_carlo):
    xs, stds, res = monte_carlo
    spread = xs.std(axis=0, ddof=1)
    ratio = np.median(stds, axis=0) / spread
    # 150 trials: the spread's relative error is ~1/sqrt(2 * 150) = 6 %; 0.75..1.33 is > 4 of them
    assert np.all((ratio > 0.75) & (ratio < 1.33)), dict(zip(res.uncertainty.names, ratio.round(3)))


def test_campaign_result_names_blocks_and_gauges(monte_carlo):
    *_, res = monte_carlo
    unc = res.uncertainty
    assert set(unc.sigma) == {"block 1 pivot", "block 2 pivot", "block 3 distance"}
    total = sum(unc.redundancy.values())
    assert total == pytest.approx(2 * 10 * 3 + 1 - unc.rank, abs=1e-6)  # sum of r_i = rows - rank
    assert unc.not_determined and res.gauges[0] in unc.not_determined
    js = res.to_json()
    assert set(js["std"]) == set(unc.names) and all(v > 0 for v in js["std"].values())


def test_predicted_tool_covariance_is_the_propagated_parameter_covariance(monte_carlo):
    *_, res = monte_carlo
    pred, unc = res.predictor
    q = np.full((1, pred.layout.robot.n_joints), 0.3)
    P0, Jp = pred.positions_and_jacobian(q)
    h = 1e-6
    for k in range(Jp.shape[2]):  # the Jacobian the prediction uses, by central differences
        kp, km = pred.kinematic.copy(), pred.kinematic.copy()
        kp[pred.columns[k]] += h
        km[pred.columns[k]] -= h
        fd = (type(pred)(pred.layout, pred.columns, kp, pred.backend).positions_and_jacobian(q)[0]
              - type(pred)(pred.layout, pred.columns, km, pred.backend).positions_and_jacobian(q)[0]) / (2 * h)
        assert np.allclose(Jp[0, :, k], fd[0], atol=1e-6)
    C = res.predicted_position_covariance(q, noise=False)
    assert np.allclose(C[0], Jp[0] @ unc.cov @ Jp[0].T)
    assert np.allclose(res.predicted_position_covariance(q, model_error=0.1) - C, unc.position_noise + 0.01 * np.eye(3))


def test_mukca_coverage_of_one_placement():
    path = ROOT / "problems" / "mukca_panda_pivot.yaml"
    spec = parse_campaign_study(yaml.safe_load(path.read_text()), path)
    plain, with_tau, held, far, correlated = study_coverage(spec, ["front"])
    assert plain["status"] == "converged" and plain["n"] == with_tau["n"] == 120
    # the deviations are MUKCa's pivot consistency (mean distance to the socket's centroid)
    assert plain["mean_deviation"] == pytest.approx(plain["consistency"], rel=1e-9)
    # Known miscalibration (docs/uncertainty.md): calibrated on one placement, the held-out
    # placements deviate ~2x more than the covariance predicts (0.75 mm RMS against 0.35 mm), so
    # NEES/3 ~ 2.2^2 ~ 4-5 and about half the rows lie inside the 95 % ellipsoid; the in-placement
    # leave-one-out model error is ~0.02 mm and barely changes it. The band guards that figure:
    # a predicted covariance twice as large (or half) would leave it.
    for row in (plain, with_tau):
        assert 2.5 < row["nees"] < 7.0 and 0.3 < row["coverage"] < 0.7
    assert 0.0 < with_tau["model_error"] < 1e-4 and with_tau["nees"] <= plain["nees"]
    # one placement: the model error from the other socket left out (refit on one socket) is
    # larger than the in-socket one and brings NEES/3 down, not to 1 (two sockets 50 mm apart see
    # nearly the same configurations; docs/uncertainty.md)
    assert held["prediction"] == "+ model error (placements)"
    assert with_tau["model_error"] < held["model_error"] < 5e-4 and held["nees"] < with_tau["nees"]
    # the model error growing with the joint-space distance from the training rows, scaled by the
    # same folds: the far placements get more of it, NEES/3 falls further (3.2 against 3.6)
    assert far["prediction"] == "+ model error (placements, distance)" and far["error_form"] == "distance"
    assert far["model_error"] > 0 and far["nees"] < held["nees"] and far["n"] == held["n"]
    # the joint-space Gaussian process fitted to the training residuals (optcal.study.campaign_gp):
    # found (0.13 mm, length scale ~0.6 rad), it lowers NEES/3 (3.2 against 4.2), not to 1
    assert correlated["prediction"] == "+ model error (correlated, REML)" and correlated["error_form"] == "correlated"
    assert correlated["model_error"] > 0 and 0.1 < correlated["length_scale"] < 5.0
    assert 1.5 < correlated["nees"] < plain["nees"] and correlated["n"] == plain["n"]


def test_deviation_error_forms_are_the_centred_covariance_of_a_row_independent_error():
    rng = np.random.default_rng(3)
    Q, Q_train = rng.normal(size=(6, 7)), rng.normal(size=(9, 7))
    Q_train[4] = Q[2]  # a held-out row at a training configuration gets no distance error of its own
    K = len(Q)
    assert np.allclose(deviation_error_forms(Q, Q_train, "uniform"), (1 - 1 / K) * np.eye(3))
    d2 = np.min(((Q[:, None] - Q_train[None]) ** 2).sum(axis=2), axis=1)
    assert d2[2] == 0.0
    A = np.eye(K) - 1.0 / K  # e = A g, g_j ~ (0, d_j^2 I) independent
    expected = (A ** 2 @ d2)[:, None, None] * np.eye(3)
    assert np.allclose(deviation_error_forms(Q, Q_train, "distance"), expected)


def test_placements_group_sockets_by_distance():
    path = ROOT / "problems" / "data" / "real" / "mukca_pivot" / "campaigns" / "panda_1_without_front.yaml"
    robot = load_robot(ROOT / "problems" / "data" / "real" / "mukca_pivot" / "panda.urdf", "panda_link0:ball_link")
    groups = placements(load_campaign(path, robot))
    assert [[b.spec["point"] for b in g] for g in groups] == [["back_high_s0", "back_high_s1"],
                                                               ["right_s0", "right_s1"]]
