"""The CasADi nlpsol back ends ('ipopt', 'sqp') beyond the conformance suite: both Hessians and
both QP solvers, tight bounds with the KKT sign check, statuses, option errors, unsupported
robust losses, and the nlpsol cache (built once per problem structure).

Problems are the conformance fixtures (tests/solvers/conformance.py): the paper robot, Table 3
errors in the reduced parametrization, 60 noise-free poses, position data.
"""
from __future__ import annotations

import numpy as np
import pytest

from optcal.errors import SolverError
from optcal.problem import Formulation
from optcal.solvers import Status, get_solver

from .conformance import (COMBINATION_TOL, HELD_OUT_TOL, LOOSE_BOUND, NEAR_TOL, SMALL_LAMBDA,
                          combination_error, held_out_error, paper_case)

TIGHT_BOUND = 0.05  # mm / deg: below most Table 3 errors, so many bounds are active
VARIANTS = [("ipopt", {}), ("ipopt", {"hessian": "exact"}), ("sqp", {}), ("sqp", {"qp_solver": "osqp"})]
_cache: dict = {}


def problem(kind="reduced", **kw):
    key = (kind, tuple(sorted(kw.items())))
    if key not in _cache:
        _cache[key] = paper_case().problem(Formulation(kind, **kw))
    return _cache[key]


def run(name, extra, kind="reduced", max_iter=100, **kw):
    key = (name, tuple(sorted(extra.items())), kind, max_iter, tuple(sorted(kw.items())))
    if key not in _cache:
        _cache[key] = get_solver(name).solve(problem(kind, **kw), {"extra": extra, "max_iter": max_iter})
    return _cache[key]


def assert_bound_kkt(prob, res, min_active=5):
    """Box-bound KKT at ``res``: feasible, some bounds active, gradient signs right.

    With ``g = J^T r`` the objective gradient (internal units): free variables have ``g = 0``;
    at an upper bound ``g <= 0`` (decreasing the objective would need to leave the box), at a
    lower bound ``g >= 0``. Tolerances are relative to the largest gradient entry.
    """
    x, lo, hi = res.x, prob.lower, prob.upper
    assert np.all(x <= hi * (1 + 1e-9)) and np.all(x >= lo * (1 + 1e-9))
    r, J = prob.residual_and_jacobian(x)
    g = (J * prob.column_scales).T @ r  # gradient in length units per entry
    at_hi = np.isclose(x, hi, rtol=1e-6, atol=0)
    at_lo = np.isclose(x, lo, rtol=1e-6, atol=0)
    free = ~(at_hi | at_lo)
    assert at_hi.sum() + at_lo.sum() >= min_active
    scale = np.max(np.abs(g))
    assert np.all(g[at_hi] <= 1e-6 * scale), g[at_hi]
    assert np.all(g[at_lo] >= -1e-6 * scale), g[at_lo]
    assert np.max(np.abs(g[free]), initial=0.0) <= 1e-5 * scale
    return g


@pytest.mark.parametrize("name, extra", VARIANTS)
def test_reduced_recovers_combinations(name, extra):
    case = paper_case()
    res = run(name, extra)
    assert res.status is Status.CONVERGED, res.reason
    assert combination_error(res, case.true_combinations) < COMBINATION_TOL
    assert held_out_error(res, case.held_out()) < HELD_OUT_TOL
    assert res.stats["hessian"] == extra.get("hessian", "gauss-newton")


FORMULATION_CASES = [
    ("constrained", {}, COMBINATION_TOL),
    ("regularized", {"lam": SMALL_LAMBDA}, NEAR_TOL),
    ("bounded", {"bounds": LOOSE_BOUND}, NEAR_TOL),
]


# osqp on the nearly singular regularized QP is not generated: see
# test_sqp_osqp_never_returns_worse_than_start
@pytest.mark.parametrize("name, extra, kind, kw, tol", [
    (name, extra, *case) for name, extra in VARIANTS for case in FORMULATION_CASES
    if not (extra.get("qp_solver") == "osqp" and case[0] == "regularized")])
def test_formulations_match_reduced(name, extra, kind, kw, tol):
    red, res = run(name, extra), run(name, extra, kind, **kw)
    assert res.status is Status.CONVERGED, res.reason
    diff = max(abs(res.combinations[k] - red.combinations[k]) for k in paper_case().analysis.kept)
    assert diff < tol, f"{name} {extra} {kind}: {diff:.3g}"
    if kind == "constrained":  # the equality constraints hold
        assert max(abs(res.parameters[d]) for d in paper_case().analysis.dropped) < 1e-9


@pytest.mark.parametrize("kind, kw", [("full", {}), ("regularized", {"lam": SMALL_LAMBDA})])
def test_sqp_osqp_never_returns_worse_than_start(kind, kw):
    """Documented limitation: OSQP steps on nearly singular QPs are inaccurate; the run must
    still end with a status and a point no worse than the start (never a silent blow-up)."""
    res = run("sqp", {"qp_solver": "osqp"}, kind, max_iter=20, **kw)
    assert res.status in (Status.CONVERGED, Status.MAX_ITERATIONS, Status.DIVERGED)
    assert res.cost <= res.history[0].cost
    if res.status is Status.DIVERGED:
        assert "best iterate returned" in res.reason


@pytest.mark.parametrize("name, extra", [("ipopt", {"hessian": "exact"}), ("sqp", {})])
def test_tight_bounds_solution_on_bounds_with_kkt_signs(name, extra):
    prob = problem("bounded", bounds=TIGHT_BOUND)
    res = run(name, extra, "bounded", max_iter=300, bounds=TIGHT_BOUND)
    assert res.status is Status.CONVERGED, res.reason
    g = assert_bound_kkt(prob, res)
    if name == "ipopt":  # Ipopt's bound multipliers: stationarity g + lam_x = 0 (internal units)
        lam = np.asarray(res.stats["lam_x"]) * prob.column_scales
        np.testing.assert_allclose(lam, -g, atol=1e-5 * np.max(np.abs(g)))


def test_tight_bounds_gauss_newton_ipopt_reaches_the_same_cost():
    """Large residual, degenerate active set: Ipopt with the GN Hessian converges linearly and
    may stop on max_iter, but at the optimal cost (measured: within 2e-11 relative)."""
    exact = run("ipopt", {"hessian": "exact"}, "bounded", max_iter=300, bounds=TIGHT_BOUND)
    gn = run("ipopt", {}, "bounded", max_iter=60, bounds=TIGHT_BOUND)
    assert gn.status in (Status.CONVERGED, Status.MAX_ITERATIONS)
    assert abs(gn.cost - exact.cost) <= 1e-8 * exact.cost


@pytest.mark.parametrize("name", ["ipopt", "sqp"])
def test_robust_loss_is_an_unsupported_pair(name):
    prob = paper_case().problem(Formulation("reduced", loss="huber", loss_scale=0.1))
    with pytest.raises(SolverError, match=rf"^solver '{name}' does not support robust losses \(loss 'huber'\)$"):
        get_solver(name).solve(prob)


@pytest.mark.parametrize("name, extra, message", [
    ("ipopt", {"hessian": "bfgs"}, "solver 'ipopt', option 'hessian': expected one of gauss-newton, exact, got 'bfgs'"),
    ("ipopt", {"qp_solver": "qrqp"}, "solver 'ipopt', option 'qp_solver': unknown (known: acceptable_tol, hessian, proximal)"),
    ("sqp", {"qp_solver": "gurobi"}, "solver 'sqp', option 'qp_solver': expected one of qrqp, osqp, got 'gurobi'"),
    ("sqp", {"proximal": -1}, "solver 'sqp', option 'proximal': expected a positive number, got -1"),
])
def test_bad_options_raise(name, extra, message):
    with pytest.raises(SolverError) as err:
        get_solver(name).solve(problem(), {"extra": extra})
    assert str(err.value) == message


@pytest.mark.parametrize("name, native", [("ipopt", "Maximum_Iterations_Exceeded"),
                                          ("sqp", "Maximum_Iterations_Exceeded")])
def test_iteration_limit_maps_to_max_iterations(name, native):
    res = get_solver(name).solve(problem(), {"max_iter": 1})
    assert res.status is Status.MAX_ITERATIONS
    assert res.stats["native_status"] == native and native in res.reason
    assert np.all(np.isfinite(res.x)) and res.cost < res.history[0].cost


@pytest.mark.parametrize("name", ["ipopt", "sqp"])
def test_status_map_is_total_over_status(name):
    solver = get_solver(name)
    assert all(isinstance(v, Status) for v in solver.STATUS_MAP.values())
    assert solver.map_status("Solve_Succeeded") is Status.CONVERGED
    assert solver.map_status("something new") is Status.SOLVER_FAILURE


@pytest.mark.parametrize("name", ["ipopt", "sqp"])
def test_history_holds_every_iterate(name):
    res = run(name, {})
    prob = problem()
    assert len(res.history) == res.iterations + 1
    assert res.history[-1].cost == pytest.approx(res.cost, rel=1e-9, abs=1e-20)
    assert res.history[1].cost < res.history[0].cost
    assert all(h.step_norm >= 0 for h in res.history)
    assert res.history[0].cost == pytest.approx(prob.cost(prob.x0))


def test_nlpsol_is_built_once_per_structure():
    """Same structure, other data (Table 3 truth): the cached nlpsol is reused, not rebuilt."""
    from optcal.solvers.ipopt import cached_nlpsol

    get_solver("ipopt").solve(problem())
    before = cached_nlpsol.cache_info()
    other = paper_case().problem(Formulation("reduced"), truth="table3")
    assert other.structure_key == problem().structure_key
    res = get_solver("ipopt").solve(other)
    get_solver("ipopt").solve(problem())
    after = cached_nlpsol.cache_info()
    assert after.misses == before.misses and after.hits == before.hits + 2
    assert res.status is Status.CONVERGED
    # Table 3 data: the reduced model fits to first order only, so ~1e-3, not 1e-6
    assert combination_error(res, paper_case().true_combinations) < 1e-2


@pytest.fixture(scope="module")
def pose_tool_problem():
    """Pose data, tool frame calibrated too (Table 3 errors + a tool offset of mm / mrad)."""
    from optcal.data import simulate_measurements
    from optcal.model import ParameterLayout
    from optcal.problem import CalibrationProblem

    case = paper_case()
    layout = ParameterLayout.for_robot(case.robot, tool=True)
    dp = np.zeros(layout.n)
    dp[:24] = case.dp_table3
    dp[layout.indices(("tool_x", "tool_y", "tool_z", "tool_roll", "tool_pitch", "tool_yaw"))] = \
        [1.0, -2.0, 0.5, 1e-3, -2e-3, 1.5e-3]
    ms = simulate_measurements(layout, case.data_reduced.q, dp, rotations=True)
    prob = CalibrationProblem(layout, ms, "pose", Formulation("reduced"))
    return prob, get_solver("gauss-newton").solve(prob)


@pytest.mark.parametrize("name", ["ipopt", "sqp", "cvxpy", "clarabel"])
def test_pose_data_with_tool_frame_agree_with_gauss_newton(pose_tool_problem, name):
    prob, ref = pose_tool_problem
    res = get_solver(name).solve(prob)
    assert res.status is Status.CONVERGED, res.reason
    assert "tool_x" in res.combinations
    assert max(abs(res.combinations[k] - ref.combinations[k]) for k in ref.combinations) < COMBINATION_TOL



@pytest.mark.parametrize("name,extra", VARIANTS[:3:2])
@pytest.mark.parametrize("measure,noise_mm", [("position", 0.0), ("pose", 0.05)])
def test_warm_start_at_the_solution_converges(name, extra, measure, noise_mm):
    """Re-solving from the solution (a warm start, a re-weighted re-solve of variance-component
    estimation) is converged at once: the tolerance relative to the starting gradient stays
    above the round-off of that gradient (it was round-off, and Ipopt ran to max_iter)."""
    import dataclasses

    from optcal.problem import CalibrationProblem

    case = paper_case()
    data = case.data_reduced
    noise = np.random.default_rng(5).normal(0.0, noise_mm, data.positions.shape)
    data = dataclasses.replace(data, positions=data.positions + noise)
    prob = CalibrationProblem(case.layout, data, measure, Formulation("reduced"))
    first = get_solver(name).solve(prob, {"extra": extra})
    assert first.status is Status.CONVERGED, first.reason
    again = get_solver(name).solve(prob, {"extra": extra, "x0": first.x})
    assert again.status is Status.CONVERGED, again.reason
    assert again.iterations <= 2
    np.testing.assert_allclose(again.x, first.x, rtol=0, atol=1e-8 * np.max(np.abs(first.x)))
