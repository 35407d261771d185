"""Measurement types and campaigns: AD Jacobian vs finite differences, gauges vs an independent
numeric null space (SVD of the Jacobian at the noise-free truth), recovery of simulated errors."""
from __future__ import annotations

import numpy as np
import pytest

from optcal.measures.campaign import load_campaign
from optcal.measures.consistency import aligned_error
from optcal.measures.fit import fit_campaign
from optcal.measures.gauges import campaign_gauges
from optcal.measurement_types.plane import fit_plane  # noqa: F401 (the start used by the plane type)
from optcal.measures.problem import CampaignProblem
from optcal.measures.simulate import simulate_campaign
from optcal.model.layout import ParameterLayout

CASES = {
    "pivots_distance": (False, False, [{"type": "pivot", "point": "s0", "rows": 8},
                                       {"type": "pivot", "point": "s1", "rows": 8},
                                       {"type": "distance", "between": ["s0", "s1"]}]),
    "pivots_only": (False, False, [{"type": "pivot", "point": "s0", "rows": 8},
                                   {"type": "pivot", "point": "s1", "rows": 8}]),
    "pivots_base": (True, False, [{"type": "pivot", "point": "s0", "rows": 8},
                                  {"type": "pivot", "point": "s1", "rows": 8},
                                  {"type": "distance", "between": ["s0", "s1"]}]),
    "planes_tool": (False, True, [{"type": "plane", "plane": "a", "rows": 8},
                                  {"type": "plane", "plane": "b", "rows": 8},
                                  {"type": "plane", "plane": "c", "rows": 8},
                                  {"type": "plane", "known": True, "rows": 6},
                                  {"type": "position", "rows": 4}]),
    "markers_tool": (False, True, [{"type": "markers", "rows": 12, "missing": 0.15,
                                    "markers": {"m1": [0, 0, 60], "m2": [40, 0, 30], "m3": [0, 50, 20]}}]),
    "pose_missing": (True, False, [{"type": "pose", "rows": 10, "missing": 0.1}]),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request, paper_robot, tmp_path_factory):
    base, tool, recipes = CASES[request.param]
    layout = ParameterLayout.for_robot(paper_robot, base=base, tool=tool)
    rng = np.random.default_rng(3)
    dp = rng.normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.5)
    path, truth = simulate_campaign(layout, dp, recipes, tmp_path_factory.mktemp(request.param), seed=4)
    problem = CampaignProblem(layout, load_campaign(path, paper_robot))
    return request.param, problem, dp, truth


def true_z(problem, dp, truth):
    z = np.concatenate([dp, np.zeros(problem.n_full - len(dp))])
    for key, ent in problem.campaign.entities.items():
        c = problem.entity_columns[key]
        if ent.kind == "plane":
            n0, u, v = ent.frame.reshape(3, 3)
            n = np.asarray(truth[f"plane_{ent.name}_normal"])
            n = n if n @ n0 > 0 else -n
            d = truth[f"plane_{ent.name}_offset"] * (1 if n @ np.asarray(truth[f"plane_{ent.name}_normal"]) > 0 else -1)
            z[c] = [n @ u / (n @ n0), n @ v / (n @ n0), d]
        else:
            z[c] = [truth[nm] for nm in ent.names]
    return z


def test_jacobian_matches_finite_differences(case):
    name, problem, dp, truth = case
    z = problem.z_start + np.random.default_rng(0).normal(0, 1e-3, problem.n_full)
    r, J = problem.full_residual_and_jacobian(z)
    h = 1e-6
    Jfd = np.empty_like(J)
    for k in range(problem.n_full):
        e = np.zeros(problem.n_full)
        e[k] = h
        Jfd[:, k] = (problem.full_residual_and_jacobian(z + e)[0] - problem.full_residual_and_jacobian(z - e)[0]) / (2 * h)
    assert np.allclose(J, Jfd, rtol=1e-5, atol=1e-6 * np.abs(J).max()), name


def test_gauges_span_the_numeric_null_space_at_the_truth(case):
    name, problem, dp, truth = case
    z = true_z(problem, dp, truth)
    r, J = problem.full_residual_and_jacobian(z)
    assert np.linalg.norm(r) < 1e-7 * problem.robot.characteristic_length() * np.sqrt(len(r)) * 1e4
    Js = J * problem.full_column_scales
    sv = np.linalg.svd(Js, compute_uv=False)
    null_dim = int(np.sum(sv <= 1e-9 * sv[0])) + (Js.shape[1] - len(sv))
    g = campaign_gauges(problem, z)
    G = g.vectors / problem.full_column_scales[:, None]
    assert np.linalg.matrix_rank(G, tol=1e-8 * np.abs(G).max()) == null_dim == g.vectors.shape[1], (name, g.words)
    assert np.linalg.norm(Js @ G) <= 1e-7 * sv[0] * np.linalg.norm(G), name


EXPECTED = {
    "pivots_distance": ["joint 1 offset: a base rotation about z"],
    "pivots_only": ["length scale: no distance", "joint 1 offset: a base rotation about z"],
    "pivots_base": ["base frame: absorbed by the unknown points (rotation about x, rotation about y, rotation "
                    "about z, translation x, translation y, translation z)"],
    "planes_tool": ["tool frame: only the tool point is measured"],
    "markers_tool": ["tool frame: absorbed by the marker offsets"],
    "pose_missing": [],
}


def test_gauges_are_named(case):
    name, problem, dp, truth = case
    words = problem.gauges.words
    for want in EXPECTED[name]:
        assert any(w.startswith(want) for w in words), (want, words)
    if name != "pivots_only":
        assert not any(w.startswith("length scale") for w in words), words


def _aligned_error(A, B, scale):
    return float(np.max(aligned_error(A, B, scale)))


def test_fit_recovers_the_simulated_errors(case):
    from optcal.kinematics import kinematics_for
    from optcal.kinematics.sampling import uniform_poses

    name, problem, dp, truth = case
    res = fit_campaign(problem)
    assert res.converged, (name, res.message)
    start = fit_campaign.__globals__["block_statistics"](problem, problem.x0)
    for b0, b1 in zip(start, res.blocks):
        assert b1["rms"] <= max(1e-2 * b0["rms"], 1e-9), (name, b0, b1)
    # on new poses the calibrated robot puts its points where the true one does, up to the gauges
    layout = problem.layout
    kin = kinematics_for(layout)
    Q = uniform_poses(layout.robot, 40, seed=11, margin=0.1)
    T_true, T_fit, T_nom = (kin.fk(Q, layout.expand(v)) for v in (dp, res.z[: layout.n], np.zeros(layout.n)))
    offsets = [np.asarray([truth[f"marker_{m}_{a}"] for a in "xyz"]) for m in ("m1", "m2", "m3")
               if f"marker_{m}_x" in truth]
    fit_offsets = [np.asarray([res.nuisance[f"marker_{m}_{a}"] for a in "xyz"]) for m in ("m1", "m2", "m3")
                   if f"marker_{m}_x" in truth]

    def points(T, offs):
        if not offs:
            return T[:, :3, 3]
        return np.concatenate([np.einsum("mij,j->mi", T[:, :3, :3], o) + T[:, :3, 3] for o in offs])

    scale = name == "pivots_only"
    err = _aligned_error(points(T_fit, fit_offsets), points(T_true, offsets), scale)
    err0 = _aligned_error(points(T_nom, offsets), points(T_true, offsets), scale)
    assert err <= 1e-2 * err0, (name, err, err0)
