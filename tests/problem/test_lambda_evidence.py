"""Type-II maximum likelihood choice of the Tikhonov weight (optcal.problem.lambda_evidence): the
criterion is the Gaussian marginal likelihood, it recovers the prior's weight where the truth is
drawn from the prior, and it keeps frames only when there are no joint errors."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from optcal.data.measurements import MeasurementSet
from optcal.kinematics import kinematics_for
from optcal.model import ParameterLayout, load_robot
from optcal.problem import CalibrationProblem, Formulation
from optcal.problem.lambda_evidence import (RLRT_CRITICAL, choose_lambda_evidence, evidence_lambda,
                                            neg_log_evidence)

from ..conftest import ROBOTS


def spectral(A, b):
    U, s, _ = np.linalg.svd(A, full_matrices=False)
    beta = U.T @ b
    return s * s, beta, float(b @ b - beta @ beta)


def linear_case(seed, tau, sigma, m=120, n=20):
    """``b = A y + N(0, sigma^2)`` with ``y ~ N(0, tau^2 I)`` (the prior the criterion assumes) and
    singular values 1 .. 1e-3; the true weight is ``sigma^2 / tau^2``."""
    rng = np.random.default_rng(seed)
    U, _ = np.linalg.qr(rng.normal(size=(m, n)))
    V, _ = np.linalg.qr(rng.normal(size=(n, n)))
    A = (U * np.logspace(0, -3, n)) @ V.T
    return A, A @ (tau * rng.normal(size=n)) + sigma * rng.normal(size=m)


def test_criterion_is_minus_twice_the_profiled_gaussian_log_likelihood():
    """F(lam) - F(lam') equals the direct -2 log N(b; 0, s^2 (I + A A^T / lam)) difference with the
    noise variance s^2 at its maximum-likelihood value, for any two weights (and lam = inf)."""
    A, b = linear_case(0, 1.0, 0.1, m=30, n=8)
    m = len(b)

    def direct(lam):
        C = np.eye(m) + (A @ A.T / lam if np.isfinite(lam) else 0.0)
        s2 = b @ np.linalg.solve(C, b) / m
        return m * np.log(s2) + np.linalg.slogdet(C)[1] + m  # -2 log L - m log(2 pi)

    lams = np.array([1e-4, 1e-2, 1.0, 100.0, np.inf])
    F = neg_log_evidence(*spectral(A, b), m, lams)
    np.testing.assert_allclose(F - F[0], [direct(v) - direct(lams[0]) for v in lams], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("tau, sigma", [(1.0, 0.1), (1.0, 0.01)])
def test_recovers_the_weight_of_the_prior_the_truth_was_drawn_from(tau, sigma):
    """Truth drawn from the prior: lambda within a decade of sigma^2 / tau^2 on every seed, a median
    error below 0.35 decade (measured: at most 0.82 / 0.46 decades, median 0.29 / 0.19)."""
    errs = []
    for seed in range(20):
        A, b = linear_case(seed, tau, sigma)
        c = evidence_lambda(*spectral(A, b), len(b))
        assert not c["frames_only"] and c["rlrt"] > RLRT_CRITICAL
        errs.append(abs(np.log10(c["lam"] / (sigma ** 2 / tau ** 2))))
        assert c["sigma2"] == pytest.approx(sigma ** 2, rel=0.5) and c["tau"] == pytest.approx(tau, rel=0.7)
    assert max(errs) < 1.0 and np.median(errs) < 0.35


def test_no_joint_errors_keeps_frames_only():
    """y = 0: the 5 % test of tau = 0 keeps frames only on (at least) 95 % of data sets; the
    statistic is exactly 0 on about half (the point mass of the boundary; measured 19 of 40)."""
    choices = [evidence_lambda(*spectral(*linear_case(seed, 0.0, 0.1)), 120) for seed in range(40)]
    assert sum(c["frames_only"] for c in choices) >= 37
    assert sum(c["rlrt"] == 0.0 for c in choices) >= 12
    assert all(c["lam"] == np.inf and c["tau"] == 0.0 for c in choices if c["frames_only"])


def test_free_columns_are_projected_out():
    """Unregularized columns (S = 0) absorb anything in their range: a large offset along them
    changes neither the choice nor the criterion's degrees of freedom."""
    rng = np.random.default_rng(2)
    A, b = linear_case(3, 1.0, 0.1, m=60, n=6)
    F = rng.normal(size=(60, 3))
    J, S = np.hstack([A, F]), np.r_[np.ones(6), np.zeros(3)]

    def problem(rhs):  # b = J x0 - r0 at x0 = 0
        return SimpleNamespace(regularization_scaling=S, kind="regularized", x0=np.zeros(9),
                               variable_layout=SimpleNamespace(names=[f"p{k}" for k in range(9)]),
                               data_residual_and_jacobian=lambda x: (-rhs, J))

    plain, shifted = choose_lambda_evidence(problem(b)), choose_lambda_evidence(problem(b + F @ [50.0, -20.0, 7.0]))
    assert plain["lam"] == pytest.approx(shifted["lam"], rel=1e-6)
    assert plain["sigma2"] == pytest.approx(shifted["sigma2"], rel=1e-6)


FANUC = load_robot(ROBOTS / "fanuc_lrmate200id.yaml")


def robot_case(seed, tau, sigma=0.02, m=40):
    """FANUC (mm) with base and tool frames: joint errors drawn from the prior of the default scaling
    (length errors N(0, tau^2), angle errors N(0, (tau / L)^2)), an offset base and tool, noise sigma."""
    layout = ParameterLayout.for_robot(FANUC, base=True, tool=True)
    rng = np.random.default_rng(seed)
    lim = FANUC.joint_limits()
    Q = rng.uniform(lim[:, 0] * 0.9, lim[:, 1] * 0.9, (m, 6))
    dp = tau * rng.normal(size=layout.n) / np.where(layout.angle_mask, FANUC.characteristic_length(), 1.0)
    dp[layout.frame_mask] = np.tile([5.0, -3.0, 20.0, 0.01, -0.02, 0.03], 2)
    pos = kinematics_for(layout).fk(Q, layout.expand(dp))[:, :3, 3] + rng.normal(0, sigma, (m, 3))
    ms = MeasurementSet(q=Q, positions=pos)
    return CalibrationProblem(layout, ms, "position", Formulation("regularized", lam=0.0), backend="numpy")


def test_on_a_simulated_robot_the_weight_is_that_of_the_true_prior():
    """The robot linearized at the closed-form frames (nonlinear truth): joint errors of 0.2 mm
    (and 0.2 mm / L rad) and 0.02 mm noise give lambda within half a decade of 0.02^2 / 0.2^2
    (measured: 0.26 decade at most); no joint errors give frames only."""
    for seed in range(3):
        c = choose_lambda_evidence(robot_case(seed, 0.2))
        assert not c["frames_only"] and abs(np.log10(c["lam"] / (0.02 / 0.2) ** 2)) < 0.5
        assert c["sigma2"] == pytest.approx(0.02 ** 2, rel=0.5)
    assert choose_lambda_evidence(robot_case(0, 0.0))["frames_only"]
