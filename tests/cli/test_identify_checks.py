"""``optcal identify`` checks of issue 11 items 4-7 on the FANUC LR Mate 200iD (parallel axes 2, 3).

Parameter selection, diagnostics on every formulation, plausibility and at-bound warnings,
``local_minimum``, default solvers, stated noise and variance-component estimation,
``--validate``, ``--residuals`` and the rows a robust loss down-weights.
"""
from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from optcal.cli import main
from optcal.data import write_measurements_csv
from optcal.data.measurements import MeasurementSet
from optcal.kinematics import kinematics_for
from optcal.model import ParameterLayout, load_robot
from optcal.problem import CalibrationProblem
from optcal.solvers import Status, get_solver

from ..conftest import ROBOTS

FANUC = ROBOTS / "fanuc_lrmate200id.yaml"
ROBOT = load_robot(FANUC)


def simulate(m=60, seed=1, sigma_p=0.02, sigma_r=None, outliers=(), base=None):
    """FANUC measurements with 0.3 mm / 0.05 deg joint errors; ``(MeasurementSet, dp_true)``."""
    layout = ParameterLayout.for_robot(ROBOT, base=base is not None)
    rng = np.random.default_rng(seed)
    lim = ROBOT.joint_limits()
    Q = rng.uniform(lim[:, 0] * 0.9, lim[:, 1] * 0.9, (m, 6))
    dp = rng.normal(0, 1, layout.n) * np.where(layout.angle_mask, np.radians(0.05), 0.3)
    if base is not None:
        dp[-6:] = base
    T = kinematics_for(layout).fk(Q, layout.expand(dp))
    pos = T[:, :3, 3] + rng.normal(0, sigma_p, (m, 3))
    for row in outliers:  # 1-based data rows
        pos[row - 1] += 20.0
    rot = None
    if sigma_r is not None:
        rot = T[:, :3, :3] @ Rotation.from_rotvec(rng.normal(0, sigma_r, (m, 3))).as_matrix()
    return MeasurementSet(q=Q, positions=pos, rotations=rot), dp


def write(tmp_path, name, ms):
    path = tmp_path / name
    write_measurements_csv(path, ROBOT, ms)
    return path


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, (json.loads(out) if code in (0, 3) and "--json" in argv else out), err


@pytest.fixture(scope="module")
def position_csv(tmp_path_factory):
    return write(tmp_path_factory.mktemp("fanuc"), "fanuc.csv", simulate()[0])


# ---- the FANUC parallel-axes acceptance case (issue 11) -------------------------------------

@pytest.mark.parametrize("solver", ["gauss-newton", "levenberg-marquardt"])
def test_fanuc_full_no_absurd_parameter_and_diagnostics(capsys, tmp_path, position_csv, solver):
    code, doc, err = run(capsys, "identify", FANUC, position_csv, "--formulation", "full", "--solver", solver,
                         "-o", tmp_path / "cal.yaml", "--json")
    assert code == 0, err
    assert doc["status"] == "converged" and doc["converged"] is True
    assert max(abs(v) for v in doc["parameters"].values()) < 1.5  # before: d2 = -1796 mm
    assert abs(doc["parameters"]["d2"] - doc["parameters"]["d3"]) < 1e-3
    rank_notes = [w for w in doc["warnings"] if w.startswith("formulation full: rank 19 of 24")]
    assert rank_notes and "d2" in rank_notes[0] and rank_notes[0] in doc["diagnostics"]
    assert rank_notes[0] in err
    assert not any("implausible" in w for w in doc["warnings"])


def test_fanuc_bounded_names_parameters_on_their_bounds_and_default_solver(capsys, tmp_path, position_csv):
    code, doc, err = run(capsys, "identify", FANUC, position_csv, "--formulation", "bounded", "--bound", "0.2",
                         "-o", tmp_path / "cal.yaml", "--json")
    assert code == 0, err
    assert doc["solver"] == "clarabel" and doc["solver_choice"] == "default solver for the bounded formulation"
    at = [w for w in doc["warnings"] if "at their bounds" in w]
    assert at, doc["warnings"]
    on_bound = [n for n, v in doc["parameters"].items() if abs(abs(v) - 0.2) < 1e-6 and not n.startswith(("theta", "alpha"))]
    assert on_bound and all(f"{n} = " in at[0] for n in on_bound)
    assert any(w.startswith("formulation bounded: rank 19") for w in doc["warnings"])


def test_implausible_joint_error_is_flagged_and_the_limit_is_settable(capsys, tmp_path, position_csv):
    # paper solver on full: the pinv split of the first-order model is fine; a tiny limit flags it
    args = ("identify", FANUC, position_csv, "-o", tmp_path / "cal.yaml", "--json")
    code, doc, _ = run(capsys, *args)
    assert not any("implausible" in w for w in doc["warnings"])
    code, doc, err = run(capsys, *args, "--plausible-length", "0.25", "--plausible-angle", "0.04")
    assert code == 0 and doc["trusted"]  # a warning, not a refusal (docs/spec.md "identify exit status")
    flagged = [w for w in doc["warnings"] if w.startswith("implausible joint errors")]
    assert flagged and "implausible joint errors" in err
    big = [n for n, v in doc["parameters"].items() if not n.startswith(("base", "tool"))
           and abs(v) > (0.04 if n.startswith(("theta", "alpha")) else 0.25)]
    assert big and all(f"{n} = " in flagged[0] for n in big)


# ---- choose what to calibrate ----------------------------------------------------------------

def test_params_and_fix_select_the_layout(capsys, tmp_path, position_csv):
    code, doc, err = run(capsys, "identify", FANUC, position_csv, "--params", "offsets,a2", "--fix", "theta1",
                         "-o", tmp_path / "cal.yaml", "--json")
    assert code == 0, err
    assert list(doc["parameters"]) == ["theta2", "a2", "theta3", "theta4", "theta5", "theta6"]
    code, doc, err = run(capsys, "analyze", FANUC, "--params", "offsets", "--base", "--fix", "base_z", "--json",
                         "--poses", "60")
    assert code == 0, err
    assert doc["parameters"] == [f"theta{i}" for i in range(1, 7)] + ["base_x", "base_y", "base_roll",
                                                                     "base_pitch", "base_yaw"]


@pytest.mark.parametrize("extra,fragment", [
    (["--params", "d9"], "option --params: unknown parameter 'd9'"),
    (["--params", "d1,,a2"], "option --params: empty name in 'd1,,a2'"),
    (["--fix", "tool_x"], "option --fix: parameter 'tool_x' belongs to the tool frame, which is not calibrated (add --tool"),
    (["--params", "frames"], "option --params: 'frames' selects nothing"),
    (["--params", "theta2", "--fix", "theta2"], "option --params: the selection leaves no parameter"),
    (["--sigma-position", "-1"], "option --sigma-position: expected a positive number, got '-1'"),
    (["--sigma-position", "abc"], "option --sigma-position: expected a finite number, got 'abc'"),
    (["--sigma-rotation", "0.01"], "option --sigma-rotation: only meaningful with --measure pose"),
    (["--plausible-angle", "inf"], "option --plausible-angle: expected a finite number, got 'inf'"),
    (["--plausible-length", "0"], "option --plausible-length: expected a positive number, got '0'"),
    (["--validate", "nowhere.csv"], "nowhere.csv"),
])
def test_bad_options_exit_2_with_one_line(capsys, tmp_path, position_csv, extra, fragment):
    out = tmp_path / "cal.yaml"
    code, _, err = run(capsys, "identify", FANUC, position_csv, "-o", out, *extra)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert fragment in err, err
    assert not out.exists()


def test_residuals_never_overwrite_an_input(capsys, tmp_path, position_csv):
    data = tmp_path / "data.csv"
    data.write_bytes(position_csv.read_bytes())
    code, _, err = run(capsys, "identify", FANUC, data, "-o", tmp_path / "cal.yaml", "--residuals", data)
    assert code == 2 and "option --residuals" in err and "is also the data file" in err
    assert data.read_bytes() == position_csv.read_bytes()


@pytest.mark.parametrize("target", ["data", "robot", "mapping"])
def test_residuals_never_overwrite_an_input_through_a_hard_link(capsys, tmp_path, position_csv, target):
    """A hard link (another name of the same file) of the data, the robot or the mapping file
    as --residuals: the data file was overwritten (only equal resolved paths were compared)."""
    import os

    data = tmp_path / "data.csv"
    data.write_bytes(position_csv.read_bytes())
    robot = tmp_path / "robot.yaml"
    robot.write_bytes(FANUC.read_bytes())
    mapping = tmp_path / "map.yaml"
    mapping.write_text("joints: [q1, q2, q3, q4, q5, q6]\nposition: [x, y, z]\nlength_unit: mm\n"
                       "joint_unit: deg\n")
    source = {"data": data, "robot": robot, "mapping": mapping}[target]
    before = source.read_bytes()
    link = tmp_path / "residuals.csv"
    os.link(source, link)
    code, _, err = run(capsys, "identify", robot, data, "--mapping", mapping, "-o", tmp_path / "cal.yaml",
                       "--residuals", link)
    assert code == 2 and "option --residuals" in err and len(err.strip().splitlines()) == 1, err
    assert source.read_bytes() == before and not (tmp_path / "cal.yaml").exists()


def test_pose_validation_needs_orientation_columns(capsys, tmp_path):
    pose = write(tmp_path, "pose.csv", simulate(sigma_r=1e-4)[0])
    code, _, err = run(capsys, "identify", FANUC, pose, "--measure", "pose", "--validate",
                       write(tmp_path, "pos.csv", simulate(seed=2)[0]), "-o", tmp_path / "cal.yaml")
    assert code == 2 and "pos.csv" in err and "missing orientation columns" in err


# ---- check and inspect -----------------------------------------------------------------------

def test_validate_reports_held_out_error_of_the_written_robot(capsys, tmp_path):
    cal_ms, dp = simulate(seed=4, sigma_r=2e-4)
    layout = ParameterLayout.for_robot(ROBOT)
    rng = np.random.default_rng(9)
    Qv = rng.uniform(*(ROBOT.joint_limits().T * 0.9), (25, 6))
    Tv = kinematics_for(layout).fk(Qv, layout.expand(dp))
    Rv = Tv[:, :3, :3] @ Rotation.from_rotvec(rng.normal(0, 2e-4, (25, 3))).as_matrix()
    val = write(tmp_path, "val.csv", MeasurementSet(Qv, Tv[:, :3, 3] + rng.normal(0, 0.02, (25, 3)), Rv))
    out = tmp_path / "cal.yaml"
    code, doc, err = run(capsys, "identify", FANUC, write(tmp_path, "cal.csv", cal_ms), "--measure", "pose",
                         "--validate", val, "-o", out, "--json")
    assert code == 0, err
    # independent: the written robot file's forward kinematics on the held-out joints
    written = load_robot(out)
    T = kinematics_for(written).fk(Qv, ParameterLayout.for_robot(written).nominal_kinematic)
    measured = np.loadtxt(val, delimiter=",", skiprows=1)[:, 6:9]
    e = np.linalg.norm(T[:, :3, 3] - measured, axis=1)
    v = doc["validation"]
    assert v["n"] == 25 and v["rms"] == pytest.approx(np.sqrt(np.mean(e ** 2)), rel=1e-6)
    ang = Rotation.from_matrix(np.einsum("mji,mjk->mik", Rv, T[:, :3, :3])).magnitude()
    assert v["rotation"]["max"] == pytest.approx(np.degrees(ang.max()), rel=1e-6)
    assert 0.01 < v["rms"] < 0.1  # noise level: the calibration generalizes
    assert doc["history"][-1]["validation_error"] == pytest.approx(v["mean"], rel=1e-9)


def test_residuals_file_matches_the_reported_residual(capsys, tmp_path):
    data = write(tmp_path, "pose.csv", simulate(seed=5, sigma_r=2e-4)[0])
    res = tmp_path / "res.csv"
    code, doc, err = run(capsys, "identify", FANUC, data, "--measure", "pose", "--residuals", res,
                         "-o", tmp_path / "cal.yaml", "--json")
    assert code == 0, err
    rows = list(csv.DictReader(res.open()))
    assert [int(r["row"]) for r in rows] == list(range(1, 61))
    comp = np.array([[float(r[k]) for k in ("ex", "ey", "ez")] for r in rows])
    norm = np.array([float(r["position_error"]) for r in rows])
    np.testing.assert_allclose(np.linalg.norm(comp, axis=1), norm, rtol=1e-12)
    assert norm.max() == pytest.approx(doc["residual"]["max"], rel=1e-9)
    rot = np.array([float(r["rotation_error"]) for r in rows])
    assert rot.max() == pytest.approx(doc["residual"]["rotation"]["max"], rel=1e-9)
    assert not list(tmp_path.glob(".res.csv.*"))  # atomic write left no temporary file


def test_robust_loss_lists_the_down_weighted_rows(capsys, tmp_path):
    data = write(tmp_path, "out.csv", simulate(seed=6, outliers=(5, 17, 33))[0])
    code, doc, err = run(capsys, "identify", FANUC, data, "--loss", "huber", "--loss-scale", "0.5",
                         "--residuals", tmp_path / "res.csv", "-o", tmp_path / "cal.yaml", "--json")
    assert code == 0, err
    assert doc["down_weighted_rows"] == [5, 17, 33]
    assert "huber loss down-weighted 3 of 60 rows: 5, 17, 33" in err
    weights = {int(r["row"]): float(r["robust_weight"]) for r in csv.DictReader((tmp_path / "res.csv").open())}
    assert all(weights[k] < 0.1 for k in (5, 17, 33)) and weights[1] == 1.0


def test_a_least_squares_fit_names_the_outlying_poses(capsys, tmp_path):
    """Three 35 mm outliers among 60 poses: the median is fine (no local_minimum), the plain fit
    says converged and names rows 5, 17, 33; the same data without them, and a huber fit of them,
    have no such warning."""
    for outliers in ((5, 17, 33), ()):
        data = write(tmp_path, "out.csv", simulate(seed=6, outliers=outliers)[0])
        code, doc, err = run(capsys, "identify", FANUC, data, "-o", tmp_path / "cal.yaml", "--json")
        assert code == 0 and doc["status"] == "converged", err
        note = [w for w in doc["warnings"] if "outliers pull" in w]
        if outliers:
            assert len(note) == 1 and "3 of 60 poses" in note[0] and "rows 5, 17, 33:" in note[0], doc["warnings"]
            assert note[0] in err
        else:
            assert note == [], doc["warnings"]
    data = write(tmp_path, "out.csv", simulate(seed=6, outliers=(5, 17, 33))[0])
    code, doc, err = run(capsys, "identify", FANUC, data, "--loss", "huber", "--loss-scale", "0.5",
                         "-o", tmp_path / "cal.yaml", "--json")
    assert code == 0 and not [w for w in doc["warnings"] if "outliers pull" in w]


def test_orientation_columns_without_measure_pose_warn(capsys, tmp_path):
    data = write(tmp_path, "pose.csv", simulate(sigma_r=1e-4)[0])
    code, doc, err = run(capsys, "identify", FANUC, data, "-o", tmp_path / "cal.yaml", "--json")
    assert code == 0
    assert any("orientation columns are present but ignored" in w for w in doc["warnings"])
    assert "add --measure pose" in err


# ---- noise: stated sigmas and variance-component estimation -------------------------------

def test_variance_components_recover_the_noise_ratio(capsys, tmp_path):
    sp, sr = 0.05, 5e-4  # mm, rad: a camera-like set-up (rotations precise), ratio 100 mm/rad
    data = write(tmp_path, "pose.csv", simulate(m=150, seed=7, sigma_p=sp, sigma_r=sr)[0])
    code, doc, err = run(capsys, "identify", FANUC, data, "--measure", "pose", "-o", tmp_path / "cal.yaml", "--json")
    assert code == 0, err
    n = doc["noise"]
    assert n["source"] == "estimated" and n["converged"] and n["rounds"] >= 2
    assert n["sigma_position"] == pytest.approx(sp, rel=0.15)
    assert n["sigma_rotation"] == pytest.approx(np.degrees(sr), rel=0.15)
    assert n["rotation_scale"] == pytest.approx(sp / sr, rel=0.25)  # the default was L = 1114 mm/rad
    # redundancy numbers sum to the degrees of freedom: rows minus identifiable parameters
    assert n["redundancy"]["position"] + n["redundancy"]["rotation"] == pytest.approx(900 - doc["analysis"]["rank"], abs=1e-6)
    # the result's iterations are the last fit's (it starts at the previous solution); the
    # human line said "0 iterations" after several fits that moved every parameter
    assert n["iterations"] >= doc["iterations"] + n["rounds"] - 1 and n["iterations"] > 0
    code, text, _ = run(capsys, "identify", FANUC, data, "--measure", "pose", "-o", tmp_path / "cal.yaml")
    # solver internals are a detail line, not part of the status line (issue 22 item 12)
    status_line = next(line for line in text.splitlines() if line.startswith("status:"))
    assert "re-weighted" not in status_line
    assert f"re-weighted fits: {n['rounds']} (rotation weight from the residuals), {n['iterations']} iterations" in text


def test_stated_sigmas_weight_rows_and_scale_the_std(capsys, tmp_path):
    data = write(tmp_path, "pose.csv", simulate(seed=8, sigma_p=0.02, sigma_r=2e-4)[0])
    docs = []
    for s in ("0.02", "0.04"):
        code, doc, err = run(capsys, "identify", FANUC, data, "--measure", "pose", "--sigma-position", s,
                             "--sigma-rotation", str(np.degrees(2e-4) * float(s) / 0.02), "-o",
                             tmp_path / "cal.yaml", "--json")
        assert code == 0, err
        assert doc["noise"]["source"] == "stated"
        docs.append(doc)
    # same ratio, so the same fit; the a-priori std doubles with the stated sigma
    assert docs[0]["parameters"] == pytest.approx(docs[1]["parameters"], abs=1e-9)
    for k, v in docs[0]["std"].items():
        assert docs[1]["std"][k] == pytest.approx(2 * v, rel=1e-9)


def test_far_above_the_stated_noise_is_a_local_minimum(capsys, tmp_path):
    data = write(tmp_path, "noisy.csv", simulate(seed=10, sigma_p=0.5)[0])
    args = ("identify", FANUC, data, "-o", tmp_path / "cal.yaml", "--json")
    code, doc, _ = run(capsys, *args, "--sigma-position", "0.5")
    assert doc["status"] == "converged"
    code, doc, err = run(capsys, *args, "--sigma-position", "0.01")
    assert code == 3 and "not written" in err  # SPEC "identify exit status"
    assert doc["status"] == "local_minimum" and doc["converged"] is False
    assert any(w.startswith("status local_minimum: median position error") for w in doc["warnings"])


@pytest.mark.parametrize("solver", ["gauss-newton", "levenberg-marquardt"])
def test_a_frame_started_half_a_turn_off_is_a_local_minimum(solver):
    true_base = {"base_x": 2000.0, "base_y": -300.0, "base_z": 50.0, "base_yaw": np.pi * 0.75}
    ms, _ = simulate(seed=11, sigma_p=0.02, sigma_r=2e-4, base=np.array([2000.0, -300, 50, 0, 0, np.pi * 0.75]))
    layout = ParameterLayout.for_robot(ROBOT, base=True).select("all", "d1,theta1")  # keep base z / yaw
    problem = CalibrationProblem(layout, ms, "pose", "reduced")

    def start(base):
        dp = np.zeros(layout.n)
        for name, value in base.items():
            dp[layout.index(name)] = value
        return problem.from_full(dp)

    wrong = dict(true_base, base_yaw=-np.pi / 4)  # 180 deg from the true 135 deg
    res = get_solver(solver).solve(problem, {"x0": start(wrong), "max_iter": 200})
    assert res.status is Status.LOCAL_MINIMUM, (res.status, res.reason, res.residual)
    assert "error" in res.reason.split("; ")[-1] and "above" in res.reason
    good = get_solver(solver).solve(problem, {"x0": start(true_base), "max_iter": 200})
    assert good.status is Status.CONVERGED and good.residual.rms < 0.1


@pytest.mark.parametrize("pitch_deg,formulation,poses", [(90, "reduced", 40), (90, "constrained", 40),
                                                         (10, "constrained", 40), (90, "reduced", 400)])
def test_a_frame_ending_at_gimbal_lock_is_named(capsys, tmp_path, pitch_deg, formulation, poses):
    """A measurement frame at pitch 90 deg: well conditioned at the closed-form start, singular
    at the exact solution (roll and yaw about one axis). The fit is right, and the warning names
    the frame's roll and yaw (it was silent, with a condition number of 1e16 in the JSON). At
    pitch 10 deg no such warning, also on ``constrained`` (whose variables hold the redundant
    parameters, fixed by the constraints: their columns are no ill-conditioning). 400 poses (2400
    rows): the same warning from the blockwise factor of the Jacobian."""
    layout = ParameterLayout.for_robot(ROBOT, base=True, tool=True)
    rng = np.random.default_rng(3)
    lim = ROBOT.joint_limits()
    Q = rng.uniform(lim[:, 0] * 0.9, lim[:, 1] * 0.9, (poses, 6))
    frames = {"base_x": 1500.0, "base_y": -800.0, "base_pitch": math.radians(pitch_deg), "base_yaw": 2.0,
              "tool_z": 150.0, "tool_roll": math.pi, "tool_yaw": 0.7}
    dp = np.array([frames.get(n, 0.0) for n in layout.names])
    dp[layout.index("theta2")], dp[layout.index("a2")] = np.radians(0.05), -0.4
    T = kinematics_for(layout).fk(Q, layout.expand(dp))
    data = write(tmp_path, "gimbal.csv", MeasurementSet(q=Q, positions=T[:, :3, 3], rotations=T[:, :3, :3]))
    code, out, err = run(capsys, "identify", FANUC, data, "--measure", "pose", "--base", "--tool",
                         "--formulation", formulation, "-o", tmp_path / "cal.yaml", "--json")
    assert code == 0 and out["status"] == "converged"
    assert out["residual"]["rms"] < 1e-9
    note = [w for w in out["warnings"] if "at the solution" in w]
    if pitch_deg != 90:
        assert note == [], note
        return
    assert len(note) == 1 and "base_roll, base_yaw" in note[0] and "base pitch +90 deg" in note[0], out["warnings"]
    assert note[0] in err


def test_joint_errors_the_data_barely_determine_are_named(capsys, tmp_path):
    """A probe on the flange axis (tool 100 mm along z6), a tracker 2 m away, position data with
    0.02 mm noise: the joint-5 parameters are nearly redundant with the tool offset (std of
    hundreds of mm / deg) and ran to implausible values; the hint said to calibrate the frames,
    which were calibrated. Now both warnings say what happened, and fixing the named parameters
    gives a converged, plausible fit."""
    layout = ParameterLayout.for_robot(ROBOT, base=True, tool=True)
    rng = np.random.default_rng(2)
    lim = ROBOT.joint_limits()
    Q = rng.uniform(lim[:, 0] * 0.9, lim[:, 1] * 0.9, (40, 6))
    frames = {"base_x": 2000.0, "base_y": 500.0, "base_z": -300.0, "base_yaw": math.radians(135),
              "tool_z": 100.0, "tool_yaw": math.radians(30)}
    dp = np.array([frames.get(n, 0.0) for n in layout.names])
    dp[layout.index("theta2")], dp[layout.index("a2")], dp[layout.index("d4")] = np.radians(0.05), -0.4, 0.3
    pos = kinematics_for(layout).fk(Q, layout.expand(dp))[:, :3, 3] + rng.normal(0, 0.02, (40, 3))
    data = write(tmp_path, "probe.csv", MeasurementSet(q=Q, positions=pos))
    argv = ["identify", FANUC, data, "--base", "--tool", "-o", tmp_path / "cal.yaml", "--json"]
    code, out, err = run(capsys, *argv)
    assert code == (0 if out["status"] == "converged" else 3)
    (vague,) = [w for w in out["warnings"] if w.startswith("poorly determined joint errors")]
    named = [n for n in ("d5", "theta5", "a5", "alpha5") if f"{n} +- " in vague]
    assert len(named) >= 2, vague
    assert not any("calibrate the frames" in w for w in out["warnings"]), out["warnings"]
    code, out, err = run(capsys, *argv, "--fix", ",".join(named))
    assert code == 0 and out["status"] == "converged", out["reason"]
    assert not any(w.startswith(("poorly", "implausible")) for w in out["warnings"]), out["warnings"]
    assert out["residual"]["rms"] < 0.05


def test_residuals_never_overwrite_the_ur_kinematics_output(capsys, tmp_path, position_csv):
    """``--residuals`` and ``--ur-kinematics`` naming one file: refused before the solve."""
    both = tmp_path / "both.yaml"
    code, _, err = run(capsys, "identify", FANUC, position_csv, "-o", tmp_path / "cal.yaml",
                       "--residuals", both, "--ur-kinematics", both)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "option --residuals" in err and "is also the --ur-kinematics file" in err, err
    assert not both.exists() and not (tmp_path / "cal.yaml").exists()
