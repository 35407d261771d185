"""Minimum-norm steps (issue 11 item 5a): three inputs, one step; the rank cap; parallel axes."""
from __future__ import annotations


import numpy as np
import pytest

from optcal.data.measurements import MeasurementSet
from optcal.kinematics import kinematics_for
from optcal.model import ParameterLayout, load_robot
from optcal.problem import CalibrationProblem
from optcal.solvers import Status, get_solver
from optcal.solvers.min_norm import minimum_norm_step, triangular_factor

from ..conftest import ROBOTS

FANUC = ROBOTS / "fanuc_lrmate200id.yaml"


def _rank_deficient(seed=0, m=40, n=8, rank=5):
    rng = np.random.default_rng(seed)
    J = rng.standard_normal((m, rank)) @ rng.standard_normal((rank, n))
    J[:, -1] += 1e-6 * rng.standard_normal(m)  # weakly identifiable: above rcond, below the cap
    return J, rng.standard_normal(m)


@pytest.mark.parametrize("mu", [0.0, 1e-2])
def test_three_inputs_give_the_same_step(mu):
    J, r = _rank_deficient()
    R, qtr = triangular_factor(J, r)
    full, k1 = minimum_norm_step(J=J, r=r, rank=5, mu=mu)
    tri, k2 = minimum_norm_step(R=R, qtr=qtr, rank=5, mu=mu)
    nrm, k3 = minimum_norm_step(normal=J.T @ J, gradient=J.T @ r, rank=5, mu=mu)
    assert k1 == k2 == k3 == 5
    np.testing.assert_allclose(tri, full, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(nrm, full, rtol=1e-6, atol=1e-9)
    # independent reference: numpy's SVD of J truncated to 5 singular values
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    ref = -Vt[:5].T @ ((U[:, :5].T @ r) * s[:5] / (s[:5] ** 2 + mu))
    np.testing.assert_allclose(full, ref, rtol=1e-9, atol=1e-12)


def test_the_cap_keeps_the_weak_direction_still():
    J, r = _rank_deficient()
    free, k = minimum_norm_step(J=J, r=r, rcond=1e-9)
    capped, kc = minimum_norm_step(J=J, r=r, rcond=1e-9, rank=5)
    assert k == 6 and kc == 5
    assert np.linalg.norm(free) > 1e4 * np.linalg.norm(capped)  # the 1e-6 direction runs away


def _fanuc_problem(noise=0.02, seed=1, m=60):
    robot = load_robot(FANUC)
    layout = ParameterLayout.for_robot(robot)
    rng = np.random.default_rng(seed)
    lim = robot.joint_limits()
    Q = rng.uniform(lim[:, 0], lim[:, 1], (m, 6))
    dp = rng.normal(0, 1, layout.n) * np.where(layout.angle_mask, np.radians(0.05), 0.3)
    T = kinematics_for(layout).fk(Q, layout.expand(dp))
    ms = MeasurementSet(q=Q, positions=T[:, :3, 3] + rng.normal(0, noise, (m, 3)))
    return CalibrationProblem(layout, ms, "position", "full"), dp


@pytest.mark.parametrize("solver", ["gauss-newton", "levenberg-marquardt"])
def test_parallel_axes_full_stays_near_nominal(solver):
    """d2/d3 of parallel axes: before issue 11 GN gave d2 = -1796 mm, d3 = +1796 mm on this set."""
    problem, dp_true = _fanuc_problem()
    res = get_solver(solver).solve(problem)
    assert res.status is Status.CONVERGED, res.reason
    d = res.parameters
    assert abs(d["d2"] - d["d3"]) < 1e-3  # minimum norm: the redundant split is even
    assert abs(d["d2"] + d["d3"] - (dp_true[4] + dp_true[8])) < 0.1  # the identifiable sum
    big = [n for n, v in d.items() if abs(v) > 1.5]  # true errors: 0.3 mm / 0.05 deg scale
    assert not big, big
    assert res.residual.rms < 0.05


def test_gauss_newton_and_lm_end_at_the_same_point_with_the_same_status():
    problem, _ = _fanuc_problem(seed=3)
    gn = get_solver("gauss-newton").solve(problem)
    lm = get_solver("levenberg-marquardt").solve(problem)
    assert gn.status is lm.status is Status.CONVERGED
    np.testing.assert_allclose(lm.x, gn.x, atol=1e-6)


@pytest.mark.parametrize("kind", ["full", "reduced", "constrained", "regularized"])
def test_lm_reports_the_status_of_gauss_newton_at_the_same_point(kind):
    """Issue 11 item 5e, on noise-free data (an exact fit: the round-off floor) and noisy data."""
    from optcal.problem import Formulation

    f = Formulation(kind, lam=1e-6) if kind == "regularized" else Formulation(kind)
    for noise in (0.0, 0.02):
        problem, _ = _fanuc_problem(noise=noise, seed=5)
        problem = CalibrationProblem(problem.layout, problem.measurements, "position", f)
        gn = get_solver("gauss-newton").solve(problem, {"max_iter": 200})
        lm = get_solver("levenberg-marquardt").solve(problem, {"max_iter": 200})
        assert gn.status is lm.status is Status.CONVERGED, (noise, gn.reason, lm.reason)
        np.testing.assert_allclose(lm.dp, gn.dp, atol=1e-6)


def test_user_constraints_that_leave_redundancy_get_the_numeric_rank_cap():
    """constrained with C holding only d2 = 0: d5, theta5, theta6, alpha6 stay redundant."""
    from optcal.problem import Formulation

    problem, _ = _fanuc_problem(seed=2)
    C = np.zeros((1, problem.layout.n))
    C[0, problem.layout.index("d2")] = 1.0
    problem = CalibrationProblem(problem.layout, problem.measurements, "position",
                                 Formulation("constrained", constraints=C))
    for solver in ("gauss-newton", "levenberg-marquardt"):
        res = get_solver(solver).solve(problem)
        assert res.status is Status.CONVERGED, res.reason
        assert abs(res.parameters["d2"]) < 1e-9
        assert max(abs(v) for v in res.parameters.values()) < 1.5, res.parameters
    gn = get_solver("gauss-newton").solve(problem)
    assert gn.stats["rank"] == 19  # 22 without the cap: weakly identifiable directions were moved


@pytest.mark.parametrize("kind", ["full", "reduced", "regularized", "constrained-user"])
def test_a_rank_cap_is_none_or_below_the_free_directions(kind):
    """The solvers rely on it: a cap is always a truncation (fewer than n_z singular values)."""
    from optcal.problem import Formulation
    from optcal.solvers.min_norm import rank_cap, step_rcond
    from optcal.solvers.space import ScaledSpace

    problem, _ = _fanuc_problem(seed=2)
    if kind == "constrained-user":
        C = np.zeros((1, problem.layout.n))
        C[0, problem.layout.index("d2")] = 1.0
        formulation = Formulation("constrained", constraints=C)
    else:
        formulation = Formulation(kind, lam=1e-6) if kind == "regularized" else Formulation(kind)
    problem = CalibrationProblem(problem.layout, problem.measurements, "position", formulation)
    space = ScaledSpace(problem)
    _, Jz = space.reduced_residual_and_jacobian(space.z(problem.x0))
    cap = rank_cap(problem, Jz, step_rcond(problem, None))
    assert cap is None or 0 < cap < Jz.shape[1]
    if kind in ("full", "constrained-user"):
        assert cap is not None
    else:
        assert cap is None
