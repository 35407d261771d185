"""A campaign runs through the formulations, solvers and robust losses of CSV data.

Noise-free simulated campaigns (pivots + distance; three unknown planes) whose true errors are 0
on the entries the reduced formulation holds (so every formulation can represent the truth):
each formulation recovers it on new poses up to the campaign's gauges; regularized and bounded
act on the robot's errors only (nuisance free); a robust loss resists outlier rows.
"""
from __future__ import annotations

import numpy as np
import pytest
import yaml

from optcal.kinematics import kinematics_for
from optcal.kinematics.sampling import uniform_poses
from optcal.measures.campaign import load_campaign
from optcal.measures.consistency import aligned_error
from optcal.measures.fit import fit_campaign
from optcal.measures.problem import CampaignProblem
from optcal.measures.simulate import simulate_campaign
from optcal.measures.validation import down_weighted_rows
from optcal.model.layout import ParameterLayout
from optcal.problem import Formulation
from optcal.errors import ProblemError
from optcal.solvers.registry import solver_class, solver_names

RECIPES = {
    "pivots": [{"type": "pivot", "point": "s0", "rows": 10}, {"type": "pivot", "point": "s1", "rows": 10},
               {"type": "distance", "between": ["s0", "s1"]}],
    "planes": [{"type": "plane", "plane": p, "rows": 12} for p in ("a", "b", "c")],
}


def exact_campaign(robot, recipes, folder, extra=()):
    """``(layout, dp, path)``: true errors zero on the entries the reduced formulation holds."""
    layout = ParameterLayout.for_robot(robot)
    dp = np.random.default_rng(3).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.5)
    for _ in range(3):
        path, _ = simulate_campaign(layout, dp, list(recipes) + list(extra), folder, seed=4)
        held = CampaignProblem(layout, load_campaign(path, robot)).gauges.redundant
        if not np.any(dp[layout.indices(held)]):
            return layout, dp, path
        dp[layout.indices(held)] = 0.0
    raise AssertionError("the held entries did not settle")


@pytest.fixture(scope="module")
def campaigns(paper_robot, tmp_path_factory):
    return {name: exact_campaign(paper_robot, recipes, tmp_path_factory.mktemp(name))
            for name, recipes in RECIPES.items()}


@pytest.fixture(params=sorted(RECIPES))
def case(request, campaigns):
    return (request.param, *campaigns[request.param])


def held_out_error(layout, dp_true, dp_fit, scale):
    """Largest tool-point error on 40 new poses after the best rigid motion (similarity with
    ``scale``: the planes carry no length), robot length unit."""
    kin = kinematics_for(layout)
    Q = uniform_poses(layout.robot, 40, seed=11, margin=0.1)
    A, B = (kin.positions(Q, layout.expand(v)) for v in (dp_fit, dp_true))
    return float(np.max(aligned_error(A, B, scale)))


FORMULATIONS = [Formulation("reduced"), Formulation("full"), Formulation("constrained"),
                Formulation("regularized", lam=1e-12), Formulation("bounded", bounds=5.0)]


@pytest.mark.parametrize("formulation", FORMULATIONS, ids=lambda f: f.kind)
def test_every_formulation_recovers_the_truth(case, formulation):
    name, layout, dp, path = case
    problem = CampaignProblem(layout, load_campaign(path, layout.robot), formulation)
    solver = "clarabel" if formulation.kind == "bounded" else "levenberg-marquardt"
    res = fit_campaign(problem, solver, {"max_iter": 200})
    assert res.converged, (name, formulation.kind, res.message)
    err0 = held_out_error(layout, dp, np.zeros(layout.n), name == "planes")
    err = held_out_error(layout, dp, res.z[: layout.n], name == "planes")
    assert err0 > 0.5 and err <= 1e-8 * layout.robot.characteristic_length(), (name, formulation.kind, err, err0)
    if formulation.kind in ("reduced", "constrained"):  # the kept robot errors are the true ones
        kept = [k for k in problem.gauges.kept if k < layout.n]
        assert np.max(np.abs(res.z[kept] - dp[kept])) <= 1e-8
    if formulation.kind == "constrained":  # every robot error a variable, C holds the redundant ones at 0
        own = np.flatnonzero(~layout.frame_mask)
        held = np.setdiff1d(own, problem.gauges.kept)
        assert np.all(np.isin(own, problem.kept)) and len(held) == len(problem.constraint_matrix) > 0
        assert np.max(np.abs(res.z[held])) <= 1e-12


def test_regularization_and_bounds_act_on_the_robot_errors_only(case):
    name, layout, dp, path = case
    campaign = load_campaign(path, layout.robot)
    reg = CampaignProblem(layout, campaign, Formulation("regularized", lam=1e4))
    nu = reg.parameter_blocks.nuisance_mask
    assert nu.sum() == len(reg.nuisance_names) > 0 and reg.n_rows == reg.n_data + reg.n_x
    assert np.all(reg.regularization_scaling[nu] == 0) and np.all(reg.regularization_scaling[~nu] > 0)
    bnd = CampaignProblem(layout, campaign, Formulation("bounded", bounds=0.01))
    assert np.all(np.isinf(bnd.upper[nu])) and np.allclose(bnd.upper[~nu], layout.from_file(np.full(layout.n, 0.01)))
    # a strong prior keeps the robot near nominal; a bound holds it inside: the nuisance still fits
    res = fit_campaign(reg, "levenberg-marquardt", {"max_iter": 200})
    assert np.max(np.abs(res.z[: layout.n])) < 0.2 * np.max(np.abs(dp))
    res = fit_campaign(bnd, "clarabel", {"max_iter": 200})
    assert np.all(np.abs(res.z[: layout.n]) <= bnd.upper[~nu] + 1e-9)
    assert res.converged and res.cost < 0.9 * bnd.cost(bnd.x0)


@pytest.mark.parametrize("solver", ["gauss-newton", "paper", "scipy", "ipopt", "sqp", "clarabel"])
def test_every_solver_takes_a_campaign(paper_robot, campaigns, solver):
    layout, dp, path = campaigns["pivots"]
    problem = CampaignProblem(layout, load_campaign(path, paper_robot))
    res = fit_campaign(problem, solver, {"max_iter": 200})
    assert res.status.value in ("converged", "local_minimum"), (solver, res.message)
    assert held_out_error(layout, dp, res.z[: layout.n], False) <= 1e-6, solver


CONSTRAINED_SOLVERS = [n for n in solver_names() if "constrained" in solver_class(n).supports]


@pytest.mark.parametrize("solver", CONSTRAINED_SOLVERS)
def test_every_constrained_solver_takes_a_campaign(paper_robot, campaigns, solver):
    layout, dp, path = campaigns["pivots"]
    problem = CampaignProblem(layout, load_campaign(path, paper_robot), Formulation("constrained"))
    res = fit_campaign(problem, solver, {"max_iter": 200})
    assert res.status.value in ("converged", "local_minimum"), (solver, res.message)
    assert held_out_error(layout, dp, res.z[: layout.n], False) <= 1e-6, solver
    assert np.max(np.abs(problem.constraint_matrix @ res.x)) <= 1e-9, solver


def test_user_constraints_hold_another_redundant_parameter(case):
    """``d2`` and ``d3`` are redundant (parallel joint axes): holding ``d3`` instead of ``d2`` by a
    user constraint gives ``d2 = d2 + d3`` of the truth and the same tool points."""
    name, layout, dp, path = case
    campaign = load_campaign(path, layout.robot)
    default = CampaignProblem(layout, campaign, Formulation("constrained"))
    held = [layout.index(n) for n in default.gauges.redundant if n in layout.names]
    assert layout.index("d2") in held and layout.index("d3") not in held
    rows = np.eye(layout.n)[[layout.index("d3") if k == layout.index("d2") else k for k in held]]
    problem = CampaignProblem(layout, campaign, Formulation("constrained", constraints=rows))
    res = fit_campaign(problem, "levenberg-marquardt", {"max_iter": 200})
    assert res.converged, res.message
    assert held_out_error(layout, dp, res.z[: layout.n], name == "planes") <= 1e-8 * layout.robot.characteristic_length()
    d2, d3 = layout.index("d2"), layout.index("d3")
    assert abs(res.z[d3]) <= 1e-12 and abs(res.z[d2] - dp[d2] - dp[d3]) <= 1e-6  # planes: weaker conditioning
    with pytest.raises(ProblemError, match=r"field 'constraints': expected a finite \(k, 24\) matrix"):
        CampaignProblem(layout, campaign, Formulation("constrained", constraints=rows[:, :5]))


def with_tracker_rows(layout, dp, path, folder, outliers=(2, 7, 14), n=20):
    """The campaign ``path`` plus a position block of ``n`` true tool points, rows ``outliers``
    (0-based) 4 length units off in x; returns the new campaign file."""
    robot = layout.robot
    Q = uniform_poses(robot, n, seed=21, margin=0.1)
    P = kinematics_for(layout).positions(Q, layout.expand(dp))
    P[list(outliers), 0] += 4.0
    f = np.array([robot.joint_factor(i) for i in range(robot.n_joints)])
    head = ",".join([f"q{i}" for i in range(1, robot.n_joints + 1)] + ["x", "y", "z"])
    (folder / "tracker.csv").write_text("\n".join([head] + [",".join(repr(float(v)) for v in [*q * f, *p])
                                                            for q, p in zip(Q, P)]) + "\n")
    doc = yaml.safe_load(path.read_text())
    doc["blocks"] = [{**b, "file": str(path.parent / b["file"])} if "file" in b else b for b in doc["blocks"]]
    doc["blocks"].append({"type": "position", "file": "tracker.csv"})
    out = folder / "with_tracker.yaml"
    out.write_text(yaml.safe_dump(doc))
    return out


def test_a_robust_loss_resists_outlier_rows(campaigns, tmp_path):
    layout, dp, path = campaigns["pivots"]
    path = with_tracker_rows(layout, dp, path, tmp_path)
    errs = {}
    for loss in ("linear", "huber", "cauchy"):
        problem = CampaignProblem(layout, load_campaign(path, layout.robot), Formulation("reduced", loss=loss,
                                                                                        loss_scale=0.05))
        res = fit_campaign(problem, "levenberg-marquardt", {"max_iter": 300})
        errs[loss] = held_out_error(layout, dp, res.z[: layout.n], False)
        if loss != "linear":
            w = problem.robust_weights(res.x)
            outliers = problem._obs_start[3] + np.array([2, 7, 14])
            assert np.all(w[outliers] < 0.1) and np.median(w) > 0.99, loss
            assert down_weighted_rows(problem, res.x) == [{"block": 4, "row": k} for k in (3, 8, 15)], loss
    assert errs["linear"] > 0.1 and errs["huber"] < 0.2 * errs["linear"] and errs["cauchy"] < 1e-3, errs
