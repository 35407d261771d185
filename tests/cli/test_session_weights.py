"""``identify A.csv B.csv ... --sessions --measure pose`` weights rotation rows as one file does
(issue 22 item 7): by the position / rotation noise ratio that variance-component estimation finds
in the residuals (:mod:`optcal.cli.session_weights`), not by the robot's characteristic length."""
from __future__ import annotations

import json

import numpy as np
import pytest

from optcal.cli import main
from optcal.kinematics.sampling import uniform_poses
from optcal.model import load_robot
from optcal.model.layout import ParameterLayout

from ..conftest import ROBOTS
from ..measures.test_sessions import FRAMES, _truth, write_session

ROBOT = ROBOTS / "zhang2022_6r.yaml"
SIGMA_P, SIGMA_R = 0.005, np.radians(0.01)  # mm per coordinate, rad per rotation component
ROWS = 40


@pytest.fixture(scope="module")
def noisy_sessions(tmp_path_factory):
    """Three pose sessions with position and rotation noise (a camera-like ratio, 29 mm/rad)."""
    robot = load_robot(ROBOT)
    folder = tmp_path_factory.mktemp("noisy_sessions")
    layout = ParameterLayout.for_robot(robot, base=True, tool=True)
    dp, rng = _truth(layout), np.random.default_rng(3)
    poses = uniform_poses(robot, 300, seed=5, margin=0.1)
    files = [folder / f"{s}.csv" for s in FRAMES]
    for path, frame in zip(files, FRAMES.values()):
        write_session(path, layout, dp, frame, poses[rng.choice(len(poses), ROWS, replace=False)], rng,
                      SIGMA_P, SIGMA_R)
    return files


def _json(capsys, *argv):
    assert main([str(a) for a in argv] + ["--json"]) in (0, 3)
    return json.loads(capsys.readouterr().out)


def test_sessions_estimate_the_rotation_weight_as_one_file_does(noisy_sessions, tmp_path, capsys):
    doc = _json(capsys, "identify", ROBOT, *noisy_sessions, "--sessions", "--tool", "--measure", "pose",
                "-o", tmp_path / "cal.yaml")
    noise = doc["noise"]
    assert noise["source"] == "estimated" and noise["converged"] and noise["rounds"] > 1
    assert noise["sigma_position"] == pytest.approx(SIGMA_P, rel=0.15)
    assert noise["sigma_rotation"] == pytest.approx(np.degrees(SIGMA_R), rel=0.15)  # robot angle unit: deg
    one = _json(capsys, "identify", ROBOT, noisy_sessions[0], "--base", "--tool", "--measure", "pose",
                "-o", tmp_path / "one.yaml")["noise"]
    assert noise["rotation_scale"] == pytest.approx(one["rotation_scale"], rel=0.1)
    assert noise["rotation_scale"] == pytest.approx(SIGMA_P / SIGMA_R, rel=0.15)


def test_a_stated_sigma_is_held(noisy_sessions, tmp_path, capsys):
    argv = ["identify", ROBOT, *noisy_sessions, "--sessions", "--tool", "--measure", "pose", "-o", tmp_path / "c.yaml"]
    noise = _json(capsys, *argv, "--sigma-rotation", "0.02")["noise"]  # deg: twice the truth, held
    assert noise["sigma_rotation"] == pytest.approx(0.02) and noise["converged"]
    assert noise["sigma_position"] == pytest.approx(SIGMA_P, rel=0.15)
    assert noise["rotation_scale"] == pytest.approx(noise["sigma_position"] / np.radians(0.02), rel=1e-2)
    doc = _json(capsys, *argv, "--sigma-rotation", "0.01", "--sigma-position", "0.005")
    assert "noise" not in doc and doc["status"] == "converged"  # both stated: nothing estimated
