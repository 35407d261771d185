"""CalibrationProblem: two back ends and the symbolic model agree; formulations, weights, errors."""
from __future__ import annotations

import numpy as np
import pytest

from optcal.errors import ProblemError
from optcal.problem import CalibrationProblem, Formulation

from ..solvers.conformance import paper_case


@pytest.fixture(scope="module")
def case():
    return paper_case()


def _x(problem, seed=0, scale=1e-3):
    return np.random.default_rng(seed).normal(0.0, scale, problem.n_x)


@pytest.mark.parametrize("measure", ["position", "pose"])
@pytest.mark.parametrize("kind", ["full", "reduced"])
def test_numpy_backend_agrees_with_casadi(case, measure, kind):
    pc = CalibrationProblem(case.layout, case.data_table3, measure, kind)
    pn = pc.with_backend("numpy")
    x = _x(pc)
    rc, Jc = pc.residual_and_jacobian(x)
    rn, Jn = pn.residual_and_jacobian(x)
    assert rc.shape == (60 * (3 if measure == "position" else 6),) and Jc.shape == (rc.size, pc.n_x)
    np.testing.assert_allclose(rn, rc, rtol=0, atol=1e-10)
    np.testing.assert_allclose(Jn, Jc, rtol=0, atol=1e-10 * max(1.0, np.abs(Jc).max()))
    np.testing.assert_allclose(pn.residual(x), rc, rtol=0, atol=1e-10)


def test_casadi_jacobian_matches_central_differences_of_the_residual(case):
    """A check of the assembled problem (weights, columns, rotation scale), not of the AD."""
    pc = CalibrationProblem(case.layout, case.data_table3, "pose", "reduced")
    x = _x(pc, 1)
    _, J = pc.residual_and_jacobian(x)
    h = 1e-6
    for k in (0, pc.n_x // 2, pc.n_x - 1):
        e = np.zeros(pc.n_x)
        e[k] = h
        fd = (pc.residual(x + e) - pc.residual(x - e)) / (2 * h)
        np.testing.assert_allclose(J[:, k], fd, atol=1e-5 * max(1.0, np.abs(fd).max()))


@pytest.mark.parametrize("kind,extra", [("reduced", {}), ("constrained", {}), ("regularized", {"lam": 1e-3})])
def test_symbolic_model_agrees_with_numeric_problem(case, kind, extra):
    pc = CalibrationProblem(case.layout, case.data_table3, "pose", Formulation(kind, **extra))
    model = pc.casadi_model()
    assert model is pc.with_backend("numpy").casadi_model()  # cached by structure
    x = _x(pc, 2)
    rw = np.linspace(0.5, 1.0, pc.n_poses)
    r, J = model.jacobian_function(x, pc.casadi_parameters(rw))
    r, J = np.asarray(r).ravel(), np.asarray(J)
    rn, Jn = pc.residual_and_jacobian(x, rw)
    np.testing.assert_allclose(r[:pc.n_rows], rn, atol=1e-10)
    np.testing.assert_allclose(J[:pc.n_rows], Jn, atol=1e-9)
    assert r.size == pc.n_data + pc.n_x  # regularization rows always present in the model
    g = np.asarray(__import__("casadi").Function("g", [model.x, model.par], [model.g])(x, pc.casadi_parameters()))
    np.testing.assert_allclose(g.ravel(), pc.constraint_matrix @ x, atol=1e-14)


def test_reduced_uses_the_identifiable_parameters(case):
    p = case.problem("reduced")
    assert p.variable_layout.names == case.analysis.kept
    assert set(case.analysis.dropped) == {"d2", "d5", "theta5", "theta6", "alpha6"}
    x = _x(p)
    dp = p.to_full(x)
    assert np.all(dp[case.layout.indices(case.analysis.dropped)] == 0.0)
    np.testing.assert_array_equal(p.from_full(dp), x)


def test_constrained_holds_the_redundant_parameters(case):
    p = case.problem("constrained")
    C = p.constraint_matrix
    assert C.shape == (5, 24)
    assert np.all(C @ case.dp_reduced_truth == 0.0) and np.any(C @ case.dp_table3 != 0.0)
    np.testing.assert_allclose(C @ p.nullspace, 0.0, atol=1e-14)
    user = np.zeros((1, 24))
    user[0, case.layout.index("d2")] = 1.0
    user[0, case.layout.index("d3")] = -1.0
    pu = case.problem(Formulation("constrained", constraints=user))
    np.testing.assert_array_equal(pu.constraint_matrix, user)


def test_regularization_rows_and_cost(case):
    lam = 0.25
    p = case.problem(Formulation("regularized", lam=lam, scaling={"d1": 3.0}))
    S = p.regularization_scaling
    L = case.robot.characteristic_length()
    assert S[case.layout.index("d1")] == 3.0 and S[case.layout.index("theta1")] == pytest.approx(L)
    x = _x(p)
    r, J = p.residual_and_jacobian(x)
    assert r.size == p.n_data + p.n_x
    np.testing.assert_allclose(r[p.n_data:], np.sqrt(lam) * S * x)
    np.testing.assert_allclose(J[p.n_data:], np.diag(np.sqrt(lam) * S))
    rd = p.data_residual(x)
    assert p.cost(x) == pytest.approx(0.5 * rd @ rd + 0.5 * lam * np.sum((S * x) ** 2))


def test_bounds_in_file_units(case):
    p = case.problem(Formulation("bounded", bounds={"d1": 0.5, "theta1": 2.0}))
    i, j = case.layout.index("d1"), case.layout.index("theta1")
    assert p.upper[i] == 0.5 and p.lower[i] == -0.5
    assert p.upper[j] == pytest.approx(np.radians(2.0))
    assert np.isinf(p.upper[case.layout.index("a1")])
    one = case.problem(Formulation("bounded", bounds=0.1))
    assert np.all(np.isfinite(one.upper)) and one.has_bounds


def test_weights_and_covariances_whiten_the_residual(case):
    from optcal.data import MeasurementSet

    d = case.data_table3
    w = np.linspace(1.0, 4.0, d.n_poses)
    cov = np.repeat(np.diag([4.0, 1.0, 0.25])[None], d.n_poses, axis=0)
    plain = CalibrationProblem(case.layout, d, "position", "reduced", analysis=case.analysis)
    weighted = CalibrationProblem(case.layout, MeasurementSet(d.q, d.positions, weights=w, covariances=cov),
                                  "position", "reduced", analysis=case.analysis)
    x = _x(plain)
    r0 = plain.data_residual(x).reshape(-1, 3)
    r1 = weighted.data_residual(x).reshape(-1, 3)
    np.testing.assert_allclose(r1, r0 * np.sqrt(w)[:, None] / np.array([2.0, 1.0, 0.5]))


def test_rotation_rows_are_scaled_by_the_length_scale(case):
    p = CalibrationProblem(case.layout, case.data_table3, "pose", "reduced")
    q = p.with_backend("casadi")
    assert p.rotation_scale == case.robot.characteristic_length()
    x = _x(p)
    r = p.data_residual(x).reshape(-1, 6)
    pu = CalibrationProblem(case.layout, case.data_table3, "pose", "reduced", rotation_scale=1.0)
    ru = pu.data_residual(x).reshape(-1, 6)
    np.testing.assert_allclose(r[:, :3], ru[:, :3])
    np.testing.assert_allclose(r[:, 3:], ru[:, 3:] * p.rotation_scale)
    assert q.n_rows == p.n_rows


def test_robust_weights_downweight_outliers(case):
    from optcal.data import MeasurementSet

    d = case.data_reduced
    pos = np.array(d.positions)
    pos[3] += [5.0, 0.0, 0.0]
    p = CalibrationProblem(case.layout, MeasurementSet(d.q, pos), "position",
                           Formulation("reduced", loss="huber", loss_scale=0.5), analysis=case.analysis)
    w = p.robust_weights(p.from_full(case.dp_reduced_truth))
    assert w[3] == pytest.approx(0.1) and np.all(np.delete(w, 3) == 1.0)


def test_lambda_choice_hook_is_called(case, monkeypatch):
    from optcal.problem import lambda_choice

    calls = []

    def choose_lambda(problem, method):
        calls.append((problem.lam, method, problem.kind))
        return 1e-4

    monkeypatch.setattr(lambda_choice, "choose_lambda", choose_lambda)
    p = case.problem(Formulation("regularized", lam="gcv"))
    assert calls == [(0.0, "gcv", "regularized")] and p.lam == 1e-4 and p.n_rows == p.n_data + p.n_x


@pytest.mark.parametrize("make,match", [
    (lambda c: Formulation("nope"), "formulation 'nope': expected one of full, reduced"),
    (lambda c: Formulation("regularized"), "field 'lambda': required"),
    (lambda c: Formulation("reduced", lam=1.0), "only regularized and bounded take a lambda"),
    (lambda c: Formulation("bounded"), "field 'bounds': required"),
    (lambda c: Formulation("full", loss="l1"), "field 'loss': expected one of linear, huber, cauchy"),
    (lambda c: Formulation("full", loss_scale=0.0), "field 'loss_scale': expected a positive number"),
    (lambda c: c.problem(Formulation("bounded", bounds={"zz": 1.0})), "unknown parameter 'zz'"),
    (lambda c: c.problem(Formulation("bounded", bounds=-1.0)), "parameter 'd1': expected a positive bound"),
    (lambda c: c.problem(Formulation("constrained", constraints=np.ones((2, 3)))),
     r"expected a finite \(k, 24\) matrix"),
    (lambda c: CalibrationProblem(c.layout, c.data_table3, "angle"), "measure 'angle'"),
    (lambda c: CalibrationProblem(c.layout, c.data_table3, backend="gpu"), "backend 'gpu'"),
])
def test_bad_formulations_and_problems(case, make, match):
    with pytest.raises(ProblemError, match=match) as info:
        make(case)
    assert "\n" not in str(info.value)


def test_pose_needs_orientations(case):
    from optcal.data import MeasurementSet
    from optcal.errors import DataError

    d = case.data_table3
    with pytest.raises(DataError, match="pose identification needs orientations"):
        CalibrationProblem(case.layout, MeasurementSet(d.q, d.positions, source="a.csv"), "pose")


def test_solving_does_not_mutate_the_problem(case):
    from optcal.solvers import get_solver

    p = case.problem("reduced")
    before = (p.lam, p.n_x, p.residual(p.x0).copy(), p.lower.copy())
    get_solver("gauss-newton").solve(p)
    assert before[0] == p.lam and before[1] == p.n_x
    np.testing.assert_array_equal(before[2], p.residual(p.x0))
    with pytest.raises(ValueError):
        p.lower[0] = 1.0
