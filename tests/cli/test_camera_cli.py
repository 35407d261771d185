"""The UR10e camera set through the plain command line (issue 11, acceptance).

``optcal identify yaml_robots/ur10e.yaml calibration.csv --mapping ... --base --tool`` from the
bare nominal file (no base/tool in it), leave-one-out on the 23 measurements:

- ``--formulation regularized`` (``--lambda gcv``), pose data: held-out position error no worse
  than the frames-only fits (``--params frames``, pose and position data); the frames are free
  of the Tikhonov term (before, it pulled the camera frame towards the file's: 47 mm held out);
- position data: the same regularized fit is held out within 15 % of frames-only (GCV on 22
  poses picks a small lambda on 3 of the 23 folds, measured 4.43 mm vs 4.04 mm);
- in every fold ``d1`` and ``theta1`` stay at their nominal values (the base frame keeps the
  camera's 0.84 m height and 90 deg yaw, not joint 1);
- ``--formulation bounded --bound 0.0015``: an in-sample fit of millimetres, not 1.6 m.
"""
from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from optcal.cli import main
from optcal.data import load_mapping, read_measurements_csv
from optcal.kinematics import kinematics_for
from optcal.model import load_robot
from optcal.model.layout import kinematic_vector

from ..conftest import REPO

ROBOT = REPO / "yaml_robots" / "ur10e.yaml"
DATA = REPO / "problems" / "data" / "real" / "ur10_camera" / "calibration.csv"
PROBLEM = REPO / "problems" / "ur10e_camera.yaml"


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("camera")
    mapping = tmp / "mapping.yaml"
    mapping.write_text(yaml.safe_dump(yaml.safe_load(PROBLEM.read_text())["mapping"]))
    robot = load_robot(ROBOT)
    ms = read_measurements_csv(DATA, robot, load_mapping(mapping))
    return tmp, mapping, robot, ms


def _cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)


def _loo_cli(capsys, setup, *options):
    """Held-out position errors ``(23,)`` and the calibrated files' joint-1 values per fold."""
    tmp, mapping, robot, ms = setup
    lines = DATA.read_text().splitlines()
    errors, joint1 = [], []
    for k in range(ms.n_poses):
        train = tmp / "train.csv"
        train.write_text("\n".join([lines[0]] + [r for i, r in enumerate(lines[1:]) if i != k]) + "\n")
        out = tmp / "cal.yaml"
        _cli(capsys, "identify", ROBOT, train, "--mapping", mapping, "--base", "--tool", "-o", out, "--json",
             *options)
        cal = load_robot(out)
        T = kinematics_for(cal).fk(ms.q[k:k + 1], kinematic_vector(cal))
        errors.append(np.linalg.norm(T[0, :3, 3] - ms.positions[k]))
        joint1.append((cal.joints[0].d - robot.joints[0].d, cal.joints[0].theta - robot.joints[0].theta))
    return np.array(errors), np.array(joint1)


def _rms(e):
    return float(np.sqrt(np.mean(e ** 2)))


def test_regularized_gcv_pose_loo_no_worse_than_frames_only(capsys, setup):
    e, joint1 = _loo_cli(capsys, setup, "--measure", "pose", "--formulation", "regularized", "--lambda", "gcv")
    frames = _loo_cli(capsys, setup, "--measure", "pose", "--params", "frames")[0]
    frames_position = _loo_cli(capsys, setup, "--measure", "position", "--params", "frames")[0]
    print(f"\nUR10e camera, pose, LOO position RMS: regularized (gcv) {_rms(e) * 1e3:.3f} mm, "
          f"frames only {_rms(frames) * 1e3:.3f} mm (position fit {_rms(frames_position) * 1e3:.3f} mm)")
    assert _rms(e) <= min(_rms(frames), _rms(frames_position))
    assert np.all(np.abs(joint1[:, 0]) < 1e-3) and np.all(np.abs(joint1[:, 1]) < 1e-3)   # d1 (m), theta1 (rad)


def test_regularized_gcv_position_loo_near_frames_only(capsys, setup):
    e, joint1 = _loo_cli(capsys, setup, "--measure", "position", "--formulation", "regularized", "--lambda", "gcv")
    frames = _loo_cli(capsys, setup, "--measure", "position", "--params", "frames")[0]
    print(f"\nUR10e camera, position, LOO position RMS: regularized (gcv) {_rms(e) * 1e3:.3f} mm, "
          f"frames only {_rms(frames) * 1e3:.3f} mm")
    assert _rms(e) <= 1.15 * _rms(frames)
    assert np.all(np.abs(joint1[:, 0]) < 1e-3) and np.all(np.abs(joint1[:, 1]) < 1e-3)


def test_reduced_pose_loo_keeps_joint_one_nominal(capsys, setup):
    e, joint1 = _loo_cli(capsys, setup, "--measure", "pose")
    assert _rms(e) < 5e-3
    assert np.all(joint1 == 0.0)        # d1, theta1 are the redundant ones: held at nominal


def test_bounded_fit_is_millimetres(capsys, setup):
    tmp, mapping, robot, ms = setup
    doc = _cli(capsys, "identify", ROBOT, DATA, "--mapping", mapping, "--base", "--tool", "--measure", "pose",
               "--formulation", "bounded", "--bound", "0.0015", "--solver", "ipopt", "-o", tmp / "b.yaml", "--json")
    assert doc["residual"]["rms"] < 5e-3
    joints = {k: v for k, v in doc["parameters"].items() if not k.startswith(("base_", "tool_"))}
    assert max(abs(v) for v in joints.values()) <= 0.0015 * (1 + 1e-6)
    assert abs(doc["parameters"]["base_z"] - 0.84) < 0.02     # the camera frame, free of the bound
