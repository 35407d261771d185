"""Tails of the predicted position error (optcal.problem.model_error): the Student t fitted to
leave-one-out errors and its 95 % ellipsoid, on samples of known distribution."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.stats

from optcal.problem.model_error import CHI2_3_95, ellipsoid_radius, estimate_tail_dof, nees


def t_errors(rng, n, nu, scale=2.0):
    """``n`` 3-d Student t errors of covariance ``scale^2 I`` (``nu = inf``: Gaussian)."""
    g = rng.normal(size=(n, 3)) * scale
    if not np.isfinite(nu):
        return g
    return g * np.sqrt((nu - 2.0) / rng.chisquare(nu, size=(n, 1)))


@pytest.mark.parametrize("nu", [5.0, np.inf])
def test_tail_dof_and_radius_cover_95_percent_of_new_errors(nu):
    rng = np.random.default_rng(1)
    C = np.tile(4.0 * np.eye(3), (1500, 1, 1))
    est = estimate_tail_dof(t_errors(rng, 1500, nu), C)
    if np.isfinite(nu):
        assert 3.5 < est < 8.0
    else:
        assert est > 30.0  # the Gaussian, or a t indistinguishable from it
    z = nees(t_errors(rng, 20000, nu), np.tile(4.0 * np.eye(3), (20000, 1, 1)))
    assert np.mean(z <= ellipsoid_radius(est)) == pytest.approx(0.95, abs=0.01)
    assert np.mean(z) / 3.0 == pytest.approx(1.0, abs=0.06)  # the covariance is that of the errors
    if np.isfinite(nu):  # the Gaussian ellipsoid under-covers heavy-tailed errors of the right covariance
        assert np.mean(z <= scipy.stats.chi2.ppf(0.95, 3)) < 0.945


def test_radius_limits_and_model_error():
    assert ellipsoid_radius(np.inf) == pytest.approx(scipy.stats.chi2.ppf(0.95, 3))
    assert ellipsoid_radius(1e6) == pytest.approx(ellipsoid_radius(np.inf), rel=1e-4)
    assert ellipsoid_radius(6.0) > ellipsoid_radius(30.0) > ellipsoid_radius(np.inf)
    rng = np.random.default_rng(2)
    e = t_errors(rng, 400, np.inf, scale=1.0)
    small = np.tile(0.01 * np.eye(3), (400, 1, 1))  # the model error carries the whole variance
    assert estimate_tail_dof(e, small, model_error=np.sqrt(0.99)) > 30.0
    assert estimate_tail_dof(e[:1], small[:1]) == np.inf


def test_tail_dof_closed_form_is_the_f_distribution_likelihood():
    """The closed-form likelihoods (no scipy.stats at an identification) pick the same ``nu`` as
    the F(3, nu) density of ``z nu / (3 (nu - 2))`` and the chi2_3 density of ``z``."""
    from optcal.problem.model_error import TAIL_DOF_GRID

    rng = np.random.default_rng(4)
    for nu_true in (3.0, 6.0, 20.0, np.inf, np.inf):
        e = t_errors(rng, 60, nu_true, scale=1.0)
        C = np.tile(np.eye(3), (60, 1, 1))
        z = nees(e, C)
        nu = TAIL_DOF_GRID[:, None]
        a = nu / (3.0 * (nu - 2.0))
        loglik = np.sum(np.log(a) + scipy.stats.f.logpdf(a * z[None, :], 3, nu), axis=1)
        k = int(np.argmax(loglik))
        gauss = np.sum(scipy.stats.chi2.logpdf(z, 3))
        expected = np.inf if gauss >= loglik[k] or k == len(TAIL_DOF_GRID) - 1 else TAIL_DOF_GRID[k]
        assert estimate_tail_dof(e, C) == expected


def test_model_error_of_another_form_per_row():
    """``tau^2 M``: ``M = c I`` scales ``tau`` by ``1 / sqrt(c)``; the mean NEES is the target."""
    from optcal.problem.model_error import estimate_model_error

    rng = np.random.default_rng(5)
    e = rng.normal(size=(200, 3)) * 2.0
    C = np.tile(0.5 * np.eye(3), (200, 1, 1))
    tau = estimate_model_error(e, C)
    assert estimate_model_error(e, C, shapes=np.tile(4.0 * np.eye(3), (200, 1, 1))) == pytest.approx(tau / 2, rel=1e-5)
    M = rng.uniform(0.1, 3.0, 200)[:, None, None] * np.eye(3)
    t = estimate_model_error(e, C, shapes=M)
    assert np.mean(nees(e, C + t ** 2 * M)) == pytest.approx(3.0, rel=1e-4)
    assert estimate_model_error(e, C, shapes=np.zeros((200, 3, 3))) == 0.0


def test_radius_of_an_estimated_scale_is_the_quantile_of_the_scale_mixture():
    """``z = u w chi2_3`` (``u = (d - 2) / chi2_d`` common scale, ``w = (nu - 2) / chi2_nu`` per
    pose): the radius is its 95 % quantile (Monte Carlo), the classical ``3 (d - 2) / d F_{3,d}``
    for Gaussian tails, and tends to the known-scale radius as ``d`` grows."""
    rng = np.random.default_rng(4)
    n, d, nu = 400_000, 30.0, 10.0
    z = (d - 2) / rng.chisquare(d, n) * (nu - 2) / rng.chisquare(nu, n) * rng.chisquare(3, n)
    got = ellipsoid_radius(nu, scale_dof=d)
    assert got == pytest.approx(np.quantile(z, 0.95), rel=0.01)
    assert ellipsoid_radius(np.inf, scale_dof=d) == pytest.approx(3 * (d - 2) / d * scipy.stats.f.ppf(0.95, 3, d))
    assert ellipsoid_radius(nu) < got and ellipsoid_radius(nu, scale_dof=1e7) == pytest.approx(ellipsoid_radius(nu),
                                                                                               rel=1e-4)
    assert ellipsoid_radius(np.inf, scale_dof=np.inf) == CHI2_3_95
