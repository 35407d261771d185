"""The joint-space Gaussian process model error of campaign coverage (optcal.study.campaign_gp),
on simulated pivot campaigns of known truth: independent seating noise alone shows no process,
a smooth error field added to the tool point is found, with a length scale of the field's."""
from __future__ import annotations

import numpy as np
import pytest

from optcal.kinematics import kinematics_for
from optcal.measures.campaign import load_campaign
from optcal.measures.fit import fit_campaign
from optcal.measures.problem import CampaignProblem
from optcal.measures.simulate import simulate_campaign
from optcal.model.layout import ParameterLayout
from optcal.study.campaign_gp import CorrelatedModelError

from ..measures.test_campaign_uncertainty import _seat_noise

RECIPES = [{"type": "pivot", "point": "s0", "rows": 25}, {"type": "pivot", "point": "s1", "rows": 25},
           {"type": "distance", "between": ["s0", "s1"], "sigma": 1e-2}]


@pytest.fixture(scope="module")
def simulated(paper_robot, tmp_path_factory):
    layout = ParameterLayout.for_robot(paper_robot, base=False, tool=False)
    dp = np.random.default_rng(3).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.5)
    return layout, dp, simulate_campaign(layout, dp, RECIPES, tmp_path_factory.mktemp("gp"), seed=4)[0]


def _fit(paper_robot, simulated, field: float):
    layout, dp, path = simulated
    rng = np.random.default_rng(3)
    kin, p_true = kinematics_for(layout), layout.expand(dp)
    B, phase = rng.normal(0, 1.0, (3, paper_robot.n_joints)), rng.uniform(0, 2 * np.pi, 3)
    camp = load_campaign(path, paper_robot)
    sigma = 1.0 / float(camp.blocks[0].weights.flat[0])  # the pivot blocks' stated sigma
    for b in camp.blocks:
        if b.type.name == "pivot":  # seating noise, and a smooth error field of the joints (length ~1 rad)
            f = field * sigma * np.sin(b.Q @ B.T + phase)
            b.Q[:] = _seat_noise(kin, p_true, b.Q, sigma * rng.normal(size=(len(b.Q), 3)) + f)
    problem = CampaignProblem(layout, camp)
    result = fit_campaign(problem)
    return CorrelatedModelError(problem, result), sigma, result


@pytest.mark.slow  # a simulated campaign and two REML fits: 5-8 s on the shared machine
def test_independent_noise_shows_no_process(paper_robot, simulated):
    gp, sigma, _ = _fit(paper_robot, simulated, 0.0)
    assert gp.tau < 0.5 * sigma
    assert 0.7 < np.sqrt(gp.hyper["phi2"]) < 1.4  # the stated noise recovered


@pytest.mark.slow
def test_smooth_error_field_is_found(paper_robot, simulated):
    gp, sigma, _ = _fit(paper_robot, simulated, 4.0)
    assert gp.tau > 1.5 * sigma and 0.2 < gp.hyper["ell"] < 3.0
    assert np.sqrt(gp.hyper["phi2"]) < 2.0  # the field is not taken for noise


@pytest.mark.slow
def test_deviation_covariance_is_that_of_the_linearized_deviations(paper_robot, simulated):
    """Monte Carlo of the linear model the covariance is exact for: draw the process on the
    training rows and on a held-out socket near them (jointly) and the noise, map the training
    errors to the robot errors by ``G`` and form the socket's centred deviations
    ``A (eps_s - J_s G eps_t)``; their covariance per row is :meth:`deviation_covariance`'s."""
    from optcal.study.campaign_gp import _kernel

    gp, sigma, result = _fit(paper_robot, simulated, 4.0)
    gp.hyper = {**gp.hyper, "tau2": (2.0 * sigma) ** 2, "ell": 1.0}
    gp.param_cov = gp.parameter_covariance()
    rng = np.random.default_rng(7)
    Qs = gp.Q[:12] + rng.normal(0, 0.3, (12, gp.Q.shape[1]))  # near the training rows: K_ts matters
    K = len(Qs)
    Jp = result.predictor[0].positions_and_jacobian(Qs)[1]
    C = gp.deviation_covariance(Jp, Qs, sigma)
    h = gp.hyper
    Qa = np.vstack([gp.Q, Qs])
    L = np.linalg.cholesky(h["tau2"] * _kernel(Qa, Qa, h["ell"]) + 1e-12 * np.eye(len(Qa)) * h["tau2"])
    A = np.eye(K) - 1.0 / K
    draws = 4000
    E = np.zeros((draws, K, 3))
    for d in range(draws):
        f = L @ rng.normal(size=(len(Qa), 3))  # (p + K, 3), independent per axis
        eps_t = np.sqrt(h["phi2"]) * rng.normal(size=gp.n)
        for ax in range(3):
            eps_t[gp.rows[:, ax]] -= gp.w[:, ax] * f[:len(gp.Q), ax]  # whitened -f on the pivot rows
        eps_s = np.sqrt(h["phi2"]) * sigma * rng.normal(size=(K, 3)) - f[len(gp.Q):]
        E[d] = A @ (eps_s - np.einsum("kia,a->ki", Jp, gp.G @ eps_t))
    emp = np.einsum("dki,dkj->kij", E, E) / draws
    assert np.allclose(emp, C, rtol=0.15, atol=0.05 * np.max(np.abs(C)))
