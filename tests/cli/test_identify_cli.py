"""``optcal identify``: docs/spec.md section 4 JSON, calibrated robot file, exit status 2 on bad input."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

from optcal.cli import main
from optcal.data import write_measurements_csv
from optcal.model import load_robot

from ..solvers.conformance import PAPER_ROBOT, paper_case

from ..conftest import REPO

UR10_CAMERA = REPO / "problems" / "data" / "real" / "ur10_camera" / "calibration.csv"


@pytest.fixture(scope="module")
def data_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("identify") / "paper.csv"
    write_measurements_csv(path, paper_case().robot, paper_case().data_reduced)
    return path


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_identify_json_and_calibrated_file(capsys, tmp_path, data_csv):
    out_yaml = tmp_path / "cal.yaml"
    code, out, err = run(capsys, "identify", PAPER_ROBOT, data_csv, "-o", out_yaml, "--json")
    assert code == 0, err
    doc = json.loads(out)
    for key in ("converged", "status", "iterations", "solver", "formulation", "parameters", "residual",
                "time_s", "combinations", "std", "history", "condition_number"):
        assert key in doc
    assert doc["converged"] is True and doc["status"] == "converged"
    assert doc["solver"] == "gauss-newton" and doc["formulation"] == "reduced"
    assert set(doc["residual"]) >= {"rms", "mean", "max"} and doc["residual"]["max"] < 1e-6
    case = paper_case()
    for k, v in case.true_combinations.items():
        assert abs(doc["combinations"][k] - v) < 1e-6
    assert len(doc["parameters"]) == 24 and abs(doc["parameters"]["d3"] - 0.62) < 1e-6
    robot = load_robot(out_yaml)
    assert robot.joints[2].d == pytest.approx(0.62, abs=1e-6) and robot.base is None and robot.tool is None
    from optcal.kinematics import kinematics_for
    from optcal.model import ParameterLayout

    T = kinematics_for(robot).fk(case.held_out().q, ParameterLayout.for_robot(robot).nominal_kinematic)
    assert np.max(np.linalg.norm(T[:, :3, 3] - case.held_out().positions, axis=1)) < 1e-6


def test_identify_table_output_and_options(capsys, tmp_path, data_csv):
    out_yaml = tmp_path / "cal.yaml"
    code, out, err = run(capsys, "identify", PAPER_ROBOT, data_csv, "-o", out_yaml, "--formulation", "bounded",
                         "--bound", "5", "--solver", "scipy", "--loss", "huber", "--loss-scale", "0.1")
    assert code == 0, err
    assert "status: converged" in out and "parameter" in out and f"wrote {out_yaml}" in out


def _identify_json(capsys, tmp_path, data_csv, *options):
    """``identify ... -o cal.yaml OPTIONS --json`` that succeeds: ``(JSON document, cal.yaml path)``."""
    out_yaml = tmp_path / "cal.yaml"
    code, out, err = run(capsys, "identify", PAPER_ROBOT, data_csv, "-o", out_yaml, *options, "--json")
    assert code == 0, err
    return json.loads(out), out_yaml


def test_pose_with_base_and_tool(capsys, tmp_path, data_csv):
    doc, out_yaml = _identify_json(capsys, tmp_path, data_csv, "--measure", "pose", "--base", "--tool")
    assert "base_x" in doc["parameters"] and "tool_yaw" in doc["parameters"]
    assert doc["analysis"]["rank"] == len(doc["analysis"]["identifiable"])
    robot = load_robot(out_yaml)
    assert robot.base is not None and robot.tool is not None


def test_iteration_limit_exits_3_and_writes_only_with_keep_best(capsys, tmp_path, data_csv):
    """SPEC "identify exit status": a run that did not converge exits 3 with the whole JSON, names
    --keep-best and writes nothing; with --keep-best it writes the (finite) best iterate."""
    out_yaml = tmp_path / "cal.yaml"
    argv = ("identify", PAPER_ROBOT, data_csv, "-o", out_yaml, "--max-iter", "1", "--solver", "paper", "--json")
    code, out, err = run(capsys, *argv)
    doc = json.loads(out)
    assert code == 3 and doc["status"] == "max_iterations" and doc["converged"] is False
    assert doc["written"] is False and "parameters" in doc and "--keep-best" in err.splitlines()[-1]
    assert not out_yaml.exists()
    code, out, err = run(capsys, *argv, "--keep-best")
    assert code == 3 and json.loads(out)["written"] is True and "--keep-best" in err.splitlines()[-1]
    values = yaml.safe_load(out_yaml.read_text())["joints"]
    assert all(math.isfinite(v) for j in values for k, v in j.items() if k in ("d", "theta", "a", "alpha"))


@pytest.mark.parametrize("extra,match", [
    (["--lambda", "1"], "formulation reduced, field 'lambda': only regularized and bounded"),
    (["--solver", "newton"], "unknown solver 'newton' (available: paper"),
    (["--formulation", "bounded", "--bound", "-1"], "option --bound: expected a positive number, got '-1'"),
    # the command line names its own option (it named the problem-file field 'bounds')
    (["--formulation", "bounded"], "option --bound: required with --formulation bounded"),
    (["--formulation", "regularized", "--lambda", "cv", "--prior", "length=1,angle=1"],
     "option --prior: sets lambda itself"),
    (["--formulation", "regularized", "--prior", "length=1"], "option --prior: give both length and angle"),
    (["--formulation", "bounded", "--bound", "1", "--lambda", "evidence"],
     "option --lambda: evidence chooses the weight of --formulation regularized only"),
    (["--cv", "1"], "option --cv: expected an integer from 2 to 60"),
    (["--solver", "paper", "--formulation", "bounded", "--bound", "1"],
     "solver 'paper' does not support the bounded formulation"),
    (["--max-iter", "x"], "option --max-iter: expected an integer"),
])
def test_bad_options_exit_2_and_write_nothing(capsys, tmp_path, data_csv, extra, match):
    out_yaml = tmp_path / "cal.yaml"
    code, out, err = run(capsys, "identify", PAPER_ROBOT, data_csv, "-o", out_yaml, *extra)
    assert code == 2 and out == ""
    assert match in err and len(err.strip().splitlines()) == 1
    assert not out_yaml.exists()


def test_bad_data_exit_2(capsys, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("q1,q2,q3,q4,q5,q6,x,y,z\n0,0,0,0,0,0,1,2,3\n0,0,0,0,0,0,1,x,3\n")
    out_yaml = tmp_path / "cal.yaml"
    code, out, err = run(capsys, "identify", PAPER_ROBOT, bad, "-o", out_yaml)
    assert code == 2 and f"measurement file '{bad}', row 2, column 'y': expected a finite number, got 'x'" in err
    assert not out_yaml.exists()
    mapping = tmp_path / "map.yaml"
    mapping.write_text("joints: [a, b, c, d, e, f]\nposition: [x, y, z]\nlength_unit: mm\njoint_unit: deg\n")
    code, out, err = run(capsys, "identify", PAPER_ROBOT, bad, "-o", out_yaml, "--mapping", mapping)
    assert code == 2 and "column 'a': missing column named by the column mapping" in err


def test_real_ur10_camera_data(capsys, tmp_path):
    mapping = tmp_path / "map.yaml"
    mapping.write_text(yaml.safe_dump({
        "joints": ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
                   "wrist_2_joint", "wrist_3_joint"],
        "position": ["x1", "y1", "z1"], "orientation": ["phix1", "phiy1", "phiz1"],
        "orientation_kind": "rpy", "length_unit": "m", "joint_unit": "rad"}))
    out_yaml = tmp_path / "ur10_cal.yaml"
    # SOURCE.txt: the arm carries UR10e dimensions; reference fits (outside the project): DH + base +
    # tool, position least squares 2.70 mm RMS in-sample; frames only 3.46 mm
    robot = REPO / "yaml_robots" / "ur10e.yaml"
    code, out, err = run(capsys, "identify", robot, UR10_CAMERA, "-o", out_yaml, "--mapping", mapping,
                         "--base", "--tool", "--json")
    assert code == 0, err
    position = json.loads(out)
    assert position["status"] == "converged" and abs(position["residual"]["rms"] - 2.70e-3) < 0.05e-3
    code, out, err = run(capsys, "identify", robot, UR10_CAMERA, "-o", out_yaml, "--mapping", mapping,
                         "--measure", "pose", "--base", "--tool", "--json")
    assert code == 0, err
    pose = json.loads(out)
    print(f"\nUR10 camera data: position fit {position['residual']['rms'] * 1e3:.3f} mm RMS; pose fit "
          f"{pose['residual']['rms'] * 1e3:.3f} mm / {pose['residual']['rotation']['rms']:.4f} rad RMS "
          f"({pose['status']}, start {pose['start']['method']})")
    assert pose["status"] == "converged" and pose["start"]["method"] == "hand-eye"
    assert position["start"]["method"] == "registration"
    assert pose["residual"]["rms"] < 5e-3 and pose["residual"]["rotation"]["rms"] < 0.02
    load_robot(out_yaml)
