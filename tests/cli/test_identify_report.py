"""``identify --validate --json`` rows (SPEC "Predicted uncertainty") and ``identify --report DIR``
on the UR10e camera set: 16 poses fitted, 7 held out."""
from __future__ import annotations

import contextlib
import io
import json
import re

import numpy as np
import pytest
import yaml

from optcal.cli import main
from optcal.data import load_mapping, read_measurements_csv
from optcal.kinematics import kinematics_for
from optcal.model import ParameterLayout, load_robot
from optcal.problem.model_error import ellipsoid_radius

from ..conftest import REPO

ROBOT = REPO / "yaml_robots" / "ur10e.yaml"
DATA = REPO / "problems" / "data" / "real" / "ur10_camera" / "calibration.csv"
PROBLEM = REPO / "problems" / "ur10e_camera.yaml"
FIGURES = {"residuals_per_pose.png", "residuals_vs_joints.png", "parameters.png", "uncertainty_map.png",
           "validation_errors.png"}


@pytest.fixture(scope="module")
def run_report(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("report")
    mapping = tmp / "mapping.yaml"
    mapping.write_text(yaml.safe_dump(yaml.safe_load(PROBLEM.read_text())["mapping"]))
    lines = DATA.read_text().splitlines()
    (tmp / "fit.csv").write_text("\n".join(lines[:17]) + "\n")
    (tmp / "held.csv").write_text("\n".join(lines[:1] + lines[17:]) + "\n")
    argv = ["identify", ROBOT, tmp / "fit.csv", "--mapping", mapping, "--base", "--tool", "--measure", "pose",
            "--validate", tmp / "held.csv", "-o", tmp / "cal.yaml", "--report", tmp / "rep", "--json"]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main([str(a) for a in argv])
    assert code == 0
    return tmp, mapping, json.loads(out.getvalue())


def test_validation_rows_are_the_held_out_errors_with_their_predicted_covariance(run_report):
    tmp, mapping, doc = run_report
    rows = doc["validation"]["rows"]
    held = read_measurements_csv(tmp / "held.csv", load_robot(ROBOT), load_mapping(mapping))
    assert [r["row"] for r in rows] == list(range(1, held.n_poses + 1))
    cal = load_robot(tmp / "cal.yaml")
    P = kinematics_for(cal).positions(held.q, ParameterLayout.for_robot(cal).nominal_kinematic)
    e = np.array([r["position_error"] for r in rows])
    assert np.allclose(e, P - held.positions, atol=1e-7)  # the calibrated file's own prediction
    C = np.array([r["predicted_position_cov"] for r in rows])
    assert C.shape == (held.n_poses, 3, 3) and np.allclose(C, C.transpose(0, 2, 1))
    assert np.all(np.linalg.eigvalsh(C) > 0)
    # noise + model error + parameter part: above the stated floor, of the size of the errors
    sigma = doc["uncertainty"]["sigma"]["position"]
    assert np.all(np.trace(C, axis1=1, axis2=2) >= 3 * sigma ** 2)
    cov = doc["validation"]["coverage"]
    z = [r["nees"] for r in rows]
    # the 95 % radius of the fit's own tails and estimated scale (docs/uncertainty.md): 7.815 for
    # the Gaussian of a known scale (tail_dof and scale_dof null)
    nu, d = doc["uncertainty"]["tail_dof"], doc["uncertainty"]["scale_dof"]
    assert cov["tail_dof"] == nu and cov["scale_dof"] == d and d > 2
    assert cov["radius_95"] == ellipsoid_radius(np.inf if nu is None else nu, scale_dof=d)
    assert 7.8 < cov["radius_95"] < 12.0
    assert cov["inside_95"] == sum(v <= cov["radius_95"] for v in z) and 0.3 < cov["mean_nees_per_dof"] < 3.0
    assert doc["uncertainty"]["correlations"] and doc["condition_number"] < 1e6


def test_report_folder_holds_the_report_and_its_figures(run_report):
    tmp, _, doc = run_report
    assert doc["report"]["report"] == str(tmp / "rep" / "report.md")
    rep = tmp / "rep"
    text = (rep / "report.md").read_text()
    assert {p.name for p in (rep / "figures").iterdir()} == FIGURES
    for name in FIGURES:
        assert f"figures/{name}" in text and (rep / "figures" / name).read_bytes()[:4] == b"\x89PNG"
    cov = doc["validation"]["coverage"]
    assert f"e^T C^-1 e <= {cov['radius_95']:.3f}" in text and f"{cov['inside_95']} of {cov['n']}" in text
    assert "position RMS (mm)" in text and "Held-out validation" in text and "± " not in text.split("## Figures")[1]
    assert not re.search(r"\d[eE][+-]?\d", text)  # no e-notation
    assert not (rep / ".staging").exists()


def test_report_folder_is_checked_before_the_solve(tmp_path, capsys):
    mapping = tmp_path / "mapping.yaml"
    mapping.write_text(yaml.safe_dump(yaml.safe_load(PROBLEM.read_text())["mapping"]))
    (tmp_path / "rep" / "report.md").mkdir(parents=True)
    code = main([str(a) for a in ["identify", ROBOT, DATA, "--mapping", mapping, "--base", "--tool",
                                  "-o", tmp_path / "cal.yaml", "--report", tmp_path / "rep"]])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "report.md" in err
    assert not (tmp_path / "cal.yaml").exists()


def test_validation_line_names_the_radius_and_the_tails(capsys):
    from optcal.cli.identify_report import print_prediction
    from optcal.problem.prediction import HeldOutPrediction

    e, C = np.array([[1.0, 0.0, 0.0], [0.0, 3.0, 0.0]]), np.tile(np.eye(3), (2, 1, 1))
    print_prediction(HeldOutPrediction(e, C), None)
    line = capsys.readouterr().out
    assert "1 of 2 held-out rows" in line and "e^T C^-1 e <= 7.815, Gaussian" in line
    print_prediction(HeldOutPrediction(e, C, tail_dof=5.0), None)
    line = capsys.readouterr().out
    assert "2 of 2 held-out rows" in line and f"e^T C^-1 e <= {ellipsoid_radius(5.0):.3f}" in line
    assert "Student t tails, nu = 5.0" in line
