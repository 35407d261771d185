"""Camera noise (optcal.problem.row_noise.fit_camera_noise) on simulated camera-like errors, truth known."""
import numpy as np

from optcal.problem.model_error import CHI2_3_95
from optcal.problem.row_noise import camera_covariances, chi2_3_sf, fit_camera_noise


def _rows(rng, k):
    """Positions of a board 0.8-2.5 m in front of a camera (a 40 deg cone about +z), and small
    parameter covariances ``(k, 3, 3)`` (0.3 mm)."""
    d = rng.uniform(0.8, 2.5, k)
    v = np.column_stack([rng.uniform(-0.35, 0.35, (k, 2)), np.ones(k)])
    P = v / np.linalg.norm(v, axis=1)[:, None] * d[:, None]
    A = rng.normal(scale=3e-4, size=(k, 3, 3))
    return P, np.einsum("kij,klj->kil", A, A) / 3.0


def _draw(rng, C):
    return np.einsum("kij,kj->ki", np.linalg.cholesky(C), rng.normal(size=(len(C), 3)))


TRUTH = (1.5e-3, 0.5e-3, 2.0, 1.0, 1.5)  # depth 1.5 mm ~ d^2, lateral 0.5 mm ~ d, at 1.5 m


def test_camera_noise_recovers_components_and_covers():
    rng = np.random.default_rng(0)
    P, Pc = _rows(rng, 600)
    E = _draw(rng, Pc + camera_covariances(P, *TRUTH))
    fit = fit_camera_noise(E, Pc, P)
    assert fit.selected and fit.p_value < 1e-6
    at_truth = fit.covariances(P[:1] * TRUTH[4] / np.linalg.norm(P[0]))[0]
    u = P[0] / np.linalg.norm(P[0])
    assert abs(np.sqrt(u @ at_truth @ u) / TRUTH[0] - 1.0) < 0.1  # depth sigma at 1.5 m
    assert abs(np.sqrt(np.trace(at_truth) - u @ at_truth @ u) / np.sqrt(2) / TRUTH[1] - 1.0) < 0.1
    assert abs(fit.los_power - 2.0) < 0.4 and abs(fit.lateral_power - 1.0) < 0.4
    Pn, Pcn = _rows(rng, 4000)  # new rows: inside the predicted 95 % ellipsoid at the nominal rate
    En = _draw(rng, Pcn + camera_covariances(Pn, *TRUTH))
    for C, lo, hi in ((Pcn + fit.covariances(Pn), 0.94, 0.96), (Pcn + fit.isotropic ** 2 * np.eye(3), 0.0, 0.93)):
        z = np.einsum("ki,ki->k", En, np.linalg.solve(C, En[..., None])[..., 0])
        inside = np.mean(z <= CHI2_3_95)
        assert lo <= inside <= hi, inside  # the isotropic noise misses the far rows' depth errors


def test_isotropic_noise_is_kept():
    rng = np.random.default_rng(1)
    chosen = []
    for _ in range(20):
        P, Pc = _rows(rng, 25)
        E = _draw(rng, Pc + (2e-3) ** 2 * np.eye(3)[None])
        chosen.append(fit_camera_noise(E, Pc, P).selected)
    assert np.mean(chosen) <= 0.15  # the test's level is 0.05
    P, Pc = _rows(rng, 400)
    fit = fit_camera_noise(_draw(rng, Pc + (2e-3) ** 2 * np.eye(3)[None]), Pc, P)
    assert abs(fit.isotropic / 2e-3 - 1.0) < 0.05 and abs(fit.los / fit.lateral - 1.0) < 0.15


def test_chi2_3_tail():
    assert abs(chi2_3_sf(CHI2_3_95) - 0.05) < 1e-9 and chi2_3_sf(0.0) == 1.0


def test_outlier_test_flags_a_gross_error_only():
    from optcal.problem.model_error import loo_outlier_test
    rng = np.random.default_rng(2)
    C = np.repeat((2e-3) ** 2 * np.eye(3)[None], 30, axis=0)
    E = _draw(rng, C)
    z, p, adj = loo_outlier_test(E, C)
    assert np.all(adj > 0.01)  # chi2_3 draws: the largest of 30 is not significant once adjusted
    E[7] = [0.02, 0.0, 0.0]  # 10 sigma
    z, p, adj = loo_outlier_test(E, C)
    assert adj[7] < 1e-10 and np.argmax(z) == 7 and abs(z[7] - 100.0) < 1e-9
    assert loo_outlier_test(E, C, model_error=0.02)[0][7] < 1.0  # a large model error explains it
