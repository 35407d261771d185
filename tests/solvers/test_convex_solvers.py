"""The sequential-convex-programming back ends ('cvxpy', 'clarabel', shared step in
optcal.solvers.convex_step) beyond the conformance suite: every QP solver and trust-region
norm, tight bounds with the KKT sign check, the two back ends giving the same step on the same
QP, native status mapping, robust losses by IRLS, DPP caching, option errors.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from optcal.data import MeasurementSet
from optcal.errors import SolverError
from optcal.problem import CalibrationProblem, Formulation
from optcal.solvers import Status, get_solver
from optcal.solvers.clarabel_qp import solve_step
from optcal.solvers.convex_step import StepQP, linearize
from optcal.solvers.cvxpy_scp import step_model

from .conformance import (COMBINATION_TOL, HELD_OUT_TOL, LOOSE_BOUND, NEAR_TOL, SMALL_LAMBDA,
                          combination_error, held_out_error, paper_case)
from .test_nlp_solvers import TIGHT_BOUND, assert_bound_kkt, problem, run

VARIANTS = [("cvxpy", {}), ("cvxpy", {"trust_region": "2"}), ("cvxpy", {"qp_solver": "osqp"}),
            ("cvxpy", {"qp_solver": "scs"}), ("clarabel", {}), ("clarabel", {"trust_region": "2"})]


@pytest.mark.parametrize("name, extra", VARIANTS)
def test_reduced_recovers_combinations(name, extra):
    case = paper_case()
    res = run(name, extra)
    assert res.status is Status.CONVERGED, res.reason
    assert combination_error(res, case.true_combinations) < COMBINATION_TOL
    assert held_out_error(res, case.held_out()) < HELD_OUT_TOL
    assert res.stats["qp_iterations"] > 0


@pytest.mark.parametrize("name, extra", [v for v in VARIANTS if v[1].get("qp_solver") is None])
@pytest.mark.parametrize("kind, kw, tol", [
    ("constrained", {}, COMBINATION_TOL),
    ("regularized", {"lam": SMALL_LAMBDA}, NEAR_TOL),
    ("bounded", {"bounds": LOOSE_BOUND}, NEAR_TOL),
])
def test_formulations_match_reduced(name, extra, kind, kw, tol):
    red, res = run(name, extra), run(name, extra, kind, **kw)
    assert res.status is Status.CONVERGED, res.reason
    diff = max(abs(res.combinations[k] - red.combinations[k]) for k in paper_case().analysis.kept)
    assert diff < tol, f"{name} {extra} {kind}: {diff:.3g}"
    if kind == "constrained":  # iterates are projected on C x = 0: the constraints hold exactly
        assert max(abs(res.parameters[d]) for d in paper_case().analysis.dropped) == 0.0


@pytest.mark.parametrize("name, extra", [("cvxpy", {}), ("clarabel", {}), ("clarabel", {"trust_region": "2"})])
def test_tight_bounds_solution_on_bounds_with_kkt_signs(name, extra):
    prob = problem("bounded", bounds=TIGHT_BOUND)
    res = run(name, extra, "bounded", max_iter=300, bounds=TIGHT_BOUND)
    assert res.status is Status.CONVERGED, res.reason
    assert_bound_kkt(prob, res)
    exact = run("ipopt", {"hessian": "exact"}, "bounded", max_iter=300, bounds=TIGHT_BOUND)
    assert abs(res.cost - exact.cost) <= 1e-9 * exact.cost


def _qps():
    """Step QPs on which both back ends must agree: equalities with a box / ball trust region
    (paper problem, constrained), tight variable bounds with a box / ball (bounded; proximal
    weight 1e-3 so that the rank-deficient QP has a well-determined solution)."""
    con, tight = problem("constrained"), problem("bounded", bounds=TIGHT_BOUND)
    return {
        "equality+box": linearize(con, con.x0, None, 0.05, "box", 1e-10)[0],
        "equality+ball": linearize(con, con.x0, None, 0.05, "2", 1e-10)[0],
        "bounds+box": linearize(tight, tight.x0, None, 1.0, "box", 1e-3)[0],
        "bounds+ball": linearize(tight, tight.x0, None, 1.0, "2", 1e-3)[0],
    }


# bounds+ball: the optimum sits on the sphere where the objective is flat to ~1e-11 over ~1e-6
# of step (measured), so the steps agree to 2e-6 there and the objectives to 1e-10.
@pytest.mark.parametrize("which, tol", [("equality+box", 1e-6), ("equality+ball", 1e-6),
                                        ("bounds+box", 1e-6), ("bounds+ball", 2e-6)])
def test_cvxpy_and_clarabel_give_the_same_step(which, tol):
    qp = _qps()[which]
    v_cl, st_cl, _ = solve_step(qp)
    v_cp, st_cp, _ = step_model(qp.structure()).solve(qp, "clarabel")
    assert get_solver("clarabel").map_status(st_cl) is Status.CONVERGED and st_cp == "optimal"
    np.testing.assert_allclose(v_cp, v_cl, atol=tol * qp.radius, rtol=0)
    assert abs(qp.objective(v_cp) - qp.objective(v_cl)) <= 1e-10 * abs(qp.objective(v_cl))
    # the step is feasible and constrained (the trust region or a bound is active)
    lo, hi = qp.box()
    idx = np.ones(qp.n, bool) if qp.norm == "box" else qp.bounded
    assert np.all(v_cl[idx] >= lo[idx] - 1e-8) and np.all(v_cl[idx] <= hi[idx] + 1e-8)
    np.testing.assert_allclose(qp.E @ v_cl, qp.e, atol=1e-8)
    tr = np.max(np.abs(v_cl)) if qp.norm == "box" else np.linalg.norm(v_cl)
    assert tr <= qp.radius * (1 + 1e-8)
    on_bound = np.isclose(v_cl[idx], lo[idx], atol=1e-8) | np.isclose(v_cl[idx], hi[idx], atol=1e-8)
    assert tr > qp.radius * (1 - 1e-6) or np.any(on_bound)


def test_first_order_qp_solvers_land_on_the_same_step():
    """SCS (and OSQP, box only: it takes no cones) through the same cvxpy model, looser."""
    qps = _qps()
    qp = qps["bounds+box"]
    v_cl = solve_step(qp)[0]
    for solver in ("osqp", "scs"):
        v, status, _ = step_model(qp.structure()).solve(qp, solver)
        assert status == "optimal"
        np.testing.assert_allclose(v, v_cl, atol=1e-6 * qp.radius)
    # SCS on the rank-deficient equality + ball QP reaches its 1e-9 tolerance or not depending on
    # the round-off of the data (a 1e-14 perturbation of g flips it, measured): it must say which
    v, status, _ = step_model(qps["equality+ball"].structure()).solve(qps["equality+ball"], "scs")
    assert status in ("optimal", "optimal_inaccurate")
    if status == "optimal":
        np.testing.assert_allclose(v, solve_step(qps["equality+ball"])[0], atol=1e-5)


def _infeasible_qp():
    """``v1 = 1`` and ``v1 = -1``: primal infeasible."""
    z = np.zeros(2)
    return StepQP(H=np.eye(2), g=z, E=np.array([[1.0, 0.0], [1.0, 0.0]]), e=np.array([1.0, -1.0]),
                  lb=np.full(2, -np.inf), ub=np.full(2, np.inf), radius=10.0, norm="box")


def test_native_infeasible_statuses_map_to_infeasible():
    qp = _infeasible_qp()
    _, st_cl, _ = solve_step(qp)
    _, st_cp, _ = step_model(qp.structure()).solve(qp, "clarabel")
    assert st_cl == "PrimalInfeasible" and st_cp in ("infeasible", "infeasible_inaccurate")
    assert get_solver("clarabel").map_status(st_cl) is Status.INFEASIBLE
    assert get_solver("cvxpy").map_status(st_cp) is Status.INFEASIBLE


def test_qp_failure_ends_the_run_with_the_mapped_status(monkeypatch):
    """A back end whose QP says 'infeasible' stops with INFEASIBLE and the current iterate."""
    solver = get_solver("clarabel")
    monkeypatch.setattr(type(solver), "make_step_solver",
                        lambda self, settings: (lambda qp: (None, "PrimalInfeasible", 3)))
    res = solver.solve(problem())
    assert res.status is Status.INFEASIBLE
    assert "PrimalInfeasible" in res.reason and np.array_equal(res.x, problem().x0)


@pytest.mark.parametrize("name", ["cvxpy", "clarabel"])
def test_iteration_limit_maps_to_max_iterations(name):
    res = get_solver(name).solve(problem(), {"max_iter": 1})
    assert res.status is Status.MAX_ITERATIONS
    assert res.iterations == 1 and res.cost < res.history[0].cost


def test_cvxpy_model_is_dpp_and_built_once_per_structure():
    from optcal.solvers.cvxpy_scp import step_model as cached

    get_solver("cvxpy").solve(problem())
    before = cached.cache_info()
    other = paper_case().problem(Formulation("reduced"), truth="table3")
    get_solver("cvxpy").solve(other)
    after = cached.cache_info()
    assert after.misses == before.misses and after.hits > before.hits
    qp = _qps()["equality+box"]
    assert step_model(qp.structure()).problem.is_dpp()


@pytest.mark.parametrize("name", ["cvxpy", "clarabel"])
def test_robust_losses_reject_outliers(name):
    """5 gross outliers (sigma 2 mm) + 5 um noise: the robust losses (IRLS, weights refreshed
    after every accepted step) recover the combinations ~100x better than least squares, and
    agree with the gauss-newton back end on the same M-estimation problem."""
    case = paper_case()
    ms = case.data_reduced
    rng = np.random.default_rng(3)
    pos = np.array(ms.positions)
    pos[[3, 17, 29, 41, 55]] += rng.normal(0.0, 2.0, (5, 3))
    pos += rng.normal(0.0, 0.005, pos.shape)
    bad = MeasurementSet(ms.q, pos)
    errors = {}
    for loss in ("linear", "huber", "cauchy"):
        prob = CalibrationProblem(case.layout, bad, "position",
                                  Formulation("reduced", loss=loss, loss_scale=0.05), analysis=case.analysis)
        res = get_solver(name).solve(prob, {"max_iter": 200})
        assert res.status is Status.CONVERGED, res.reason
        errors[loss] = combination_error(res, case.true_combinations)
        if loss != "linear":
            ref = get_solver("gauss-newton").solve(prob, {"max_iter": 200})
            assert max(abs(res.combinations[k] - ref.combinations[k]) for k in case.analysis.kept) < 1e-6
    assert errors["linear"] > 1.0
    assert errors["huber"] < 0.05 and errors["cauchy"] < 0.02


@pytest.mark.parametrize("name, extra, message", [
    ("cvxpy", {"qp_solver": "osqp", "trust_region": "2"},
     "solver 'cvxpy', option 'qp_solver': 'osqp' takes no second-order cone; use trust_region "
     "'box' or qp_solver 'clarabel' / 'scs'"),
    ("cvxpy", {"qp_solver": "mosek"}, "solver 'cvxpy', option 'qp_solver': expected one of clarabel, osqp, "
                                      "scs, got 'mosek'"),
    ("clarabel", {"qp_solver": "scs"}, "solver 'clarabel', option 'qp_solver': unknown (known: gtol, "
                                       "max_radius, proximal, radius, trust_region)"),
    ("clarabel", {"trust_region": "1"}, "solver 'clarabel', option 'trust_region': expected one of box, 2, "
                                        "got '1'"),
    ("clarabel", {"radius": 0}, "solver 'clarabel', option 'radius': expected a positive number, got 0"),
])
def test_bad_options_raise(name, extra, message):
    with pytest.raises(SolverError) as err:
        get_solver(name).solve(problem(), {"extra": extra})
    assert str(err.value) == message


def test_clarabel_at_the_optimum_of_a_far_frame_pose_fit_converges():
    """A pose fit with a measurement frame 2 m away (noise 0.02 mm, 1e-4 rad), re-weighted by
    variance-component estimation: at the optimum a step's predicted decrease is below the
    tolerance while its actual change is round-off; the step was rejected, and the QP of the
    shrunken trust region failed (clarabel InsufficientProgress -> solver_failure on a good fit)."""
    import dataclasses

    from scipy.spatial.transform import Rotation

    from optcal.data import simulate_measurements
    from optcal.kinematics.sampling import uniform_poses
    from optcal.model import ParameterLayout, load_robot
    from optcal.problem.variance_components import solve_weighted

    robot = load_robot(Path(__file__).parents[2] / "yaml_robots" / "abb_irb140.yaml")
    layout = ParameterLayout.for_robot(robot, base=True, tool=True)
    truth = {"theta2": 0.05, "a2": -0.4, "alpha3": 0.03, "d4": 0.3, "theta5": -0.04, "base_x": 2000,
             "base_y": 500, "base_z": -300, "base_roll": 30, "base_pitch": 10, "base_yaw": 135,
             "tool_x": 5, "tool_z": 200, "tool_yaw": 90}
    dp = layout.from_file(np.array([truth.get(n, 0.0) for n in layout.names]))
    rng = np.random.default_rng(1)
    data = simulate_measurements(layout, uniform_poses(robot, 40, 1), dp, rotations=True)
    turn = Rotation.from_rotvec(rng.normal(0, 1e-4, (data.n_poses, 3))).as_matrix()
    data = dataclasses.replace(data, positions=data.positions + rng.normal(0, 0.02, data.positions.shape),
                               rotations=data.rotations @ turn)
    solver = get_solver("clarabel")
    result, problem, _ = solve_weighted(
        CalibrationProblem(layout, data, "pose", Formulation("constrained")),
        lambda p, x0: solver.solve(p, {} if x0 is None else {"x0": x0}))
    assert result.status is Status.CONVERGED, result.reason
    reference = get_solver("gauss-newton").solve(problem, {"x0": result.x})
    assert result.cost <= reference.cost * (1 + 1e-9)
