"""``optcal identify|analyze ROBOT CAMPAIGN.yaml``: JSON nuisance and gauges, calibrated file written."""
from __future__ import annotations

import json

import numpy as np
import pytest

from optcal.cli import main
from optcal.measures.simulate import simulate_campaign
from optcal.model.layout import ParameterLayout
from tests.conftest import ROBOTS


def pivot_campaign(robot, folder, seed, points=("s0", "s1")):
    """Two sockets and their distance, simulated for the robot with fixed errors: ``(path, truth)``."""
    layout = ParameterLayout.for_robot(robot)
    dp = np.random.default_rng(5).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.3)
    return simulate_campaign(layout, dp, [{"type": "pivot", "point": points[0], "rows": 8},
                                          {"type": "pivot", "point": points[1], "rows": 8},
                                          {"type": "distance", "between": list(points)}], folder, seed=seed)


@pytest.fixture(scope="module")
def campaign(paper_robot, tmp_path_factory):
    return pivot_campaign(paper_robot, tmp_path_factory.mktemp("cli"), 2)


def test_identify_campaign_json(campaign, tmp_path, capsys):
    path, truth = campaign
    out = tmp_path / "cal.yaml"
    assert main(["identify", str(ROBOTS / "zhang2022_6r.yaml"), str(path), "-o", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["status"] == "converged" and out.is_file()
    assert set(doc["nuisance"]) == {f"point_s{k}_{a}" for k in (0, 1) for a in "xyz"}
    assert any(g.startswith("joint 1 offset: a base rotation about z") for g in doc["gauges"])
    assert not any(g.startswith("length scale") for g in doc["gauges"])
    pts = [np.array([doc["nuisance"][f"point_s{k}_{a}"] for a in "xyz"]) for k in (0, 1)]
    true = [np.array([truth[f"point_s{k}_{a}"] for a in "xyz"]) for k in (0, 1)]
    assert abs(np.linalg.norm(pts[0] - pts[1]) - np.linalg.norm(true[0] - true[1])) < 1e-3
    assert all(b["rms"] < 1e-2 for b in doc["blocks"])


def test_analyze_campaign_names_the_base_gauge(campaign, capsys):
    path, _ = campaign
    assert main(["analyze", str(ROBOTS / "zhang2022_6r.yaml"), str(path), "--base", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert any(g.startswith("base frame: absorbed by the unknown points") for g in doc["gauges"])
    assert "base_x" in doc["redundant"] and "point_s0_x" in doc["identifiable"]
    assert "d2: redundant with d3" in doc["robot_redundancies"]


@pytest.mark.parametrize("option", [["--keep", "d2"], ["--cv", "5"]])
def test_options_a_campaign_does_not_take_are_one_line(campaign, tmp_path, capsys, option):
    """An option the campaign path does not implement is refused before any work (never ignored)."""
    path, _ = campaign
    out = tmp_path / "cal.yaml"
    assert main(["identify", str(ROBOTS / "zhang2022_6r.yaml"), str(path), *option, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and f"option {option[0]}: not available with a campaign file" in err
    assert not out.exists()


@pytest.fixture(scope="module")
def other_placement(paper_robot, tmp_path_factory):
    """The same robot's sockets at another placement (its own unknown points)."""
    return pivot_campaign(paper_robot, tmp_path_factory.mktemp("other"), 7, ("t0", "t1"))[0]


@pytest.mark.parametrize("options", [["--formulation", "regularized", "--lambda", "1e-9"],
                                     ["--formulation", "full", "--solver", "scipy"],
                                     ["--formulation", "constrained", "--solver", "gauss-newton"],
                                     ["--formulation", "constrained", "--solver", "sqp"],
                                     ["--formulation", "bounded", "--bound", "2", "--solver", "ipopt"],
                                     ["--loss", "cauchy", "--loss-scale", "0.01"]])
def test_identify_campaign_takes_the_formulations_solvers_and_losses(campaign, tmp_path, capsys, options):
    path, _ = campaign
    out = tmp_path / "cal.yaml"
    assert main(["identify", str(ROBOTS / "zhang2022_6r.yaml"), str(path), "-o", str(out), "--json", *options]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["status"] == "converged" and out.is_file() and all(b["rms"] < 1e-3 for b in doc["blocks"])
    assert doc["formulation"].startswith(options[1] if options[0] == "--formulation" else "reduced(cauchy")


def test_identify_campaign_residuals_and_validation(campaign, other_placement, tmp_path, capsys):
    path, _ = campaign
    out, res = tmp_path / "cal.yaml", tmp_path / "res.csv"
    assert main(["identify", str(ROBOTS / "zhang2022_6r.yaml"), str(path), "-o", str(out), "--json",
                 "--residuals", str(res), "--validate", str(other_placement)]) == 0
    doc = json.loads(capsys.readouterr().out)
    lines = res.read_text().splitlines()
    assert lines[0] == "block,type,row,error,robust_weight,r1,r2,r3" and len(lines) == 1 + 8 + 8 + 1
    assert lines[-1].startswith("3,distance,1,") and lines[-1].endswith(",,")  # one row of three
    errors = [float(ln.split(",")[3]) for ln in lines[1:17]]
    assert max(errors) == pytest.approx(max(doc["blocks"][0]["max"], doc["blocks"][1]["max"]))
    v = doc["validation"]
    assert v["campaign"] == str(other_placement) and set(v["calibrated"]["fitted"]) == {
        f"point_t{k}_{a}" for k in (0, 1) for a in "xyz"}
    for nominal, calibrated in zip(v["nominal"]["blocks"], v["calibrated"]["blocks"]):
        assert calibrated["rms"] < 0.01 * nominal["rms"], (nominal, calibrated)
    assert v["calibrated"]["pivot"]["mean"] < 0.01 * v["nominal"]["pivot"]["mean"]


@pytest.mark.parametrize("options, words", [
    (["--formulation", "bounded", "--bound", "1", "--solver", "paper"], "solver 'paper' does not support the bounded"),
    (["--formulation", "regularized", "--lambda", "cv"], "option --lambda: cv works on the rows"),
    (["--formulation", "regularized", "--lambda", "evidence"], "option --lambda: evidence works on the rows"),
    (["--loss", "huber", "--solver", "ipopt"], "does not support the robust loss huber")])
def test_campaign_option_errors_are_one_line(campaign, tmp_path, capsys, options, words):
    path, _ = campaign
    out = tmp_path / "cal.yaml"
    assert main(["identify", str(ROBOTS / "zhang2022_6r.yaml"), str(path), "-o", str(out), *options]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and words in err and not out.exists()


def test_validate_takes_a_csv_as_one_block(campaign, tmp_path, capsys, paper_robot):
    """``--validate OTHER.csv``: a campaign of one ``--measure`` block, nothing to fit (no nuisance)."""
    path, _ = campaign
    rows = ["q1,q2,q3,q4,q5,q6,x,y,z"] + [",".join(["0"] * 6 + ["1", "2", "3"])] * 4
    csv = tmp_path / "tracker.csv"
    csv.write_text("\n".join(rows) + "\n")
    out = tmp_path / "cal.yaml"
    assert main(["identify", str(ROBOTS / "zhang2022_6r.yaml"), str(path), "-o", str(out), "--json",
                 "--validate", str(csv)]) == 0
    v = json.loads(capsys.readouterr().out)["validation"]
    assert v["calibrated"]["fitted"] == [] and [b["type"] for b in v["calibrated"]["blocks"]] == ["position"]
    assert v["nominal"]["blocks"][0]["rows"] == 4 and v["nominal"]["blocks"][0]["rms"] > 0


def test_identify_campaign_into_a_urdf_puts_the_tool_where_tool_link_says(tmp_path, capsys):
    """``--tool-link`` names where a campaign's calibrated tool point goes, as for CSV data."""
    folder = ROBOTS.parent / "problems" / "data" / "real" / "mukca_pivot"
    out = tmp_path / "cal.urdf"
    assert main(["identify", str(folder / "iiwa14.urdf"), str(folder / "campaigns" / "kuka_14_front.yaml"),
                 "--chain", "base_link:ball_link", "--tool", "--tool-link", "probe_tip", "-o", str(out),
                 "--json"]) == 0
    capsys.readouterr()
    text = out.read_text()
    assert '<link name="probe_tip"' in text and "ball_link_optcal_tool" not in text
