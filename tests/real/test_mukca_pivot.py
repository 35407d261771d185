"""MUKCa pivot data (Franka Panda #1, KUKA iiwa 14; MIT): calibrated on one socket-tool placement,
judged on the others by the pivot consistency MUKCa reports, nominal vs calibrated."""
from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from optcal.cli import main
from optcal.measures.campaign import load_campaign
from optcal.measures.consistency import pivot_consistency, removed_percent
from optcal.measures.fit import fit_campaign
from optcal.measures.problem import CampaignProblem
from optcal.model import ParameterLayout, load_robot
from tests.conftest import PROBLEMS, SHARED_REAL

FOLDER = SHARED_REAL / "mukca_pivot"
CAMPAIGNS = FOLDER / "campaigns"
ROBOTS = {"panda_1": ("panda.urdf", "panda_link0:ball_link"), "kuka_14": ("iiwa14.urdf", "base_link:ball_link")}


def test_folder_carries_its_licence():
    assert "MIT License" in (FOLDER / "LICENSE").read_text()
    assert "platonics-delft/kinematics_calibration" in (FOLDER / "SOURCE.txt").read_text()


@pytest.mark.parametrize("robot_name,train,test,nominal_over", [
    ("kuka_14", "front", "left_back", 2.5), ("panda_1", "right", "front", 10.0)])
def test_one_placement_calibrates_the_others(robot_name, train, test, nominal_over):
    urdf, chain = ROBOTS[robot_name]
    robot = load_robot(FOLDER / urdf, chain=chain)
    layout = ParameterLayout.for_robot(robot, tool=True)
    problem = CampaignProblem(layout, load_campaign(CAMPAIGNS / f"{robot_name}_{train}.yaml", robot))
    res = fit_campaign(problem)
    assert res.converged, res.message
    assert any(w.startswith("tool frame: only the tool point is measured") for w in res.gauges)
    held = load_campaign(CAMPAIGNS / f"{robot_name}_{test}.yaml", robot)
    nom = pivot_consistency(layout, np.zeros(layout.n), held)
    cal = pivot_consistency(layout, res.z[: layout.n], held)
    assert cal["mean"] * nominal_over < nom["mean"], (nom["mean"], cal["mean"])
    assert abs(cal["distances"][0]["error"]) < abs(nom["distances"][0]["error"])
    # the fitted sockets are 50 mm apart (the distance block) and the training rows consistent
    s0, s1 = (np.array([res.nuisance[f"point_{p}_{a}"] for a in "xyz"]) for p in ("s0", "s1"))
    assert abs(np.linalg.norm(s0 - s1) - 0.050) < 2e-4


def test_campaign_study_writes_its_report(tmp_path, capsys):
    doc = yaml.safe_load((PROBLEMS / "mukca_iiwa_pivot.yaml").read_text().replace("data/real", str(SHARED_REAL)))
    doc["fits"] = [f for f in doc["fits"] if f["label"] in ("front", "front + MUKCa prior")]
    problem = tmp_path / "p.yaml"
    problem.write_text(yaml.safe_dump(doc))
    assert main(["run", str(problem), "-o", str(tmp_path / "out"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    fit, prior = out["fits"]
    assert fit["status"] == "converged" and fit["test_consistency"] < 0.5 * fit["test_consistency_nominal"]
    # MUKCa's regularizer as a prior (1.3 mm / 1.3 mrad) moves the held-out figure by < 5 %
    assert prior["prior"] == {"length": 0.0013, "angle": 0.0013} and fit["prior"] == {}
    assert prior["test_consistency"] == pytest.approx(fit["test_consistency"], rel=0.05)
    report = (tmp_path / "out" / "report.md").read_text()
    assert "test consistency" in report and "0.347" in report
    assert (tmp_path / "out" / "figures" / "campaign.png").stat().st_size > 1000


def _spec(name):
    from optcal.study.campaign_file import parse_campaign_study
    path = PROBLEMS / name
    return parse_campaign_study(yaml.safe_load(path.read_text()), path)


@pytest.fixture(scope="module")
def panda_nominal():
    """Each shipped Panda #1 placement's consistency for the nominal URDF, ``{placement: m}``."""
    urdf, chain = ROBOTS["panda_1"]
    robot = load_robot(FOLDER / urdf, chain=chain)
    layout = ParameterLayout.for_robot(robot, tool=True)
    return {p: pivot_consistency(layout, np.zeros(layout.n), load_campaign(CAMPAIGNS / f"panda_1_{p}.yaml",
                                                                          robot))["mean"]
            for p in ("front", "right", "back-high")}


def test_published_split_is_identified_by_its_nominal_figure(panda_nominal):
    """MUKCa's README split (train front, test side_right + window = the shipped right + back-high):
    the nominal test figure it prints (7.79 mm) is that of these test placements, of no other."""
    spec, nominal = _spec("mukca_panda_published_split.yaml"), panda_nominal
    fit = spec.fits[0]
    assert fit["train"].name == "panda_1_front.yaml"
    assert sorted(t.name for t in fit["test"]) == ["panda_1_back-high.yaml", "panda_1_right.yaml"]
    published = spec.published["nominal_test"]
    close = [train for train in nominal
             if abs(np.mean([v for p, v in nominal.items() if p != train]) - published) < 0.02 * published]
    assert close == ["front"], nominal


def test_published_figures_are_not_all_those_of_the_shipped_data(panda_nominal):
    """MUKCa's README (@b8b4c584, from compute_improved_performance.py --model panda_1) prints, in
    optcal's metric (the same as MUKCa's ``mean_absolute_error``): train 8.28 -> 0.168 mm, test
    7.79 -> 0.347 mm, and a mean per-placement "percentage of removed error" of 94.92 on the test
    set. On the shipped placements (the repository's data/panda_1 @ba76a9f7 under newer names),
    nominal URDF: the test nominal figure is matched, the train one by no choice of placements, and
    no calibration of right + back-high with a 0.347 mm mean removes as little as 94.92 %."""
    pub, nominal = _spec("mukca_panda_published_split.yaml").published, panda_nominal
    test = [nominal["right"], nominal["back-high"]]
    assert np.mean(test) == pytest.approx(pub["nominal_test"], rel=0.02)
    # the train figure: no non-empty set of shipped placements has that nominal mean
    subsets = [[p for i, p in enumerate(nominal) if m >> i & 1] for m in range(1, 8)]
    means = [np.mean([nominal[p] for p in sub]) for sub in subsets]
    assert min(abs(m - pub["nominal_train"]) for m in means) > 0.02 * pub["nominal_train"], means
    # MUKCa's train percentage (97.97) is 1 - 0.168 / 8.28: one training placement
    train = removed_percent([pub["nominal_train"]], [pub["train"]])
    assert train == pytest.approx(pub["removed_percent_train"], abs=0.01)
    # the least error removed with a 0.347 mm mean: all of it on the placement of smaller nominal
    worst = [2 * pub["value"] if n == min(test) else 0.0 for n in test]
    assert removed_percent(test, worst) > pub["removed_percent_test"]
    assert removed_percent([2.0, 4.0], [0.5, 0.5]) == pytest.approx(100 * (1 - (0.25 + 0.125) / 2))


@pytest.fixture(scope="module")
def scale_choice():
    """The joint-scale candidate on one placement (back-high) and on two (all but front)."""
    from optcal.model.joint_terms import wanted_terms, with_joint_terms
    from optcal.study.campaign_select import choose_model
    urdf, chain = ROBOTS["panda_1"]
    robot = load_robot(FOLDER / urdf, chain=chain)
    small = ParameterLayout.for_robot(robot, tool=True)
    big = ParameterLayout.for_robot(with_joint_terms(robot, wanted_terms("all,scale")), tool=True).select(
        "all,scale", None)
    out = {}
    for name in ("back-high", "without_front"):
        path = CAMPAIGNS / f"panda_1_{name}.yaml"
        problem = CampaignProblem(small, load_campaign(path, robot))
        res = fit_campaign(problem, options={"max_iter": 300})
        out[name] = (problem, res, *choose_model(problem, res, big, load_campaign(path, big.robot), {}, 0.01, 300))
    return out


def test_selection_does_not_extrapolate_a_scale_one_placement_cannot_determine(scale_choice):
    """Back-high alone: the F test finds the joint scale significant (p < 0.01) but it adds more
    prediction variance over the workspace than it changes (it then transfers at 3.7 mm against
    1.4): not kept. Two placements determine it: kept."""
    problem, res, chosen, _, test = scale_choice["back-high"]
    risk = test["workspace"]
    assert test["f_kept"] and test["p"] < 0.01
    assert risk["sd_big"] > 2 * risk["sd_small"] and 2 * (risk["sd_big"] ** 2 - risk["sd_small"] ** 2) > risk["change"] ** 2
    assert not risk["kept"] and not test["kept"] and chosen is problem
    problem, res, chosen, chosen_res, test = scale_choice["without_front"]
    assert test["f_kept"] and test["workspace"]["kept"] and test["kept"]
    assert chosen is not problem and chosen.n_x == problem.n_x + 7 and chosen_res.converged


def test_workspace_variance_is_the_linearized_tool_point_variance(scale_choice):
    """tool_predictions' covariance trace = J_p Cov J_p^T with J_p by central differences (joint
    scale columns included)."""
    from optcal.kinematics import kinematics_for
    from optcal.kinematics.sampling import uniform_poses
    from optcal.study.campaign_select import tool_predictions
    problem, res = scale_choice["without_front"][2:4]
    layout = problem.layout
    Q = uniform_poses(layout.robot, 5, seed=4, margin=0.1)
    P, V = tool_predictions(problem, res, Q)
    kin, dp = kinematics_for(layout), res.z[: layout.n]
    own = [i for i, k in enumerate(problem.kept) if k < layout.n]
    J = np.empty((len(Q), 3, len(own)))
    for j, i in enumerate(own):
        e = np.zeros(layout.n)
        e[problem.kept[i]] = 1e-6
        J[:, :, j] = (kin.positions(Q, layout.expand(dp + e)) - kin.positions(Q, layout.expand(dp - e))) / 2e-6
    want = np.einsum("kia,ab,kib->k", J, res.uncertainty.cov[np.ix_(own, own)], J)
    assert np.allclose(P, kin.positions(Q, layout.expand(dp)))
    assert np.allclose(V, want, rtol=1e-5) and np.all(want > 0)
