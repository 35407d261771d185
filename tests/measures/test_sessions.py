"""Several measurement sessions (issue 20 item 4): one robot, one base (and tool) frame per session.

A simulated robot with known errors is measured in three sessions: A, B a few mm and 0.3 deg
from A, C 2 m away and yawed by 120 deg. The truth is computed with the numpy forward kinematics
(:mod:`optcal.kinematics.vectorized`), independent of the CasADi model the fit uses.
"""
from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from optcal.cli import main
from optcal.errors import ProblemError
from optcal.transforms import frame_matrix
from optcal.kinematics.vectorized import fk
from optcal.measures.campaign import load_campaign
from optcal.measures.fit import fit_campaign
from optcal.measures.problem import CampaignProblem
from optcal.measurement_types.registry import measure_type
from optcal.measures.sessions import plan_sessions, session_report
from optcal.model import load_robot
from optcal.model.layout import ParameterLayout, kinematic_slices
from optcal.kinematics.sampling import uniform_poses
from tests.conftest import ROBOTS

DEG = np.pi / 180
FRAMES = {  # true measurement frames (robot length unit mm, radians): xyz, rpy
    "A": ([100.0, -50.0, 20.0], [0.01, -0.02, 0.3]),
    "B": ([103.0, -48.0, 21.5], [0.01 + 0.3 * DEG, -0.02, 0.3 + 0.1 * DEG]),
    "C": ([2000.0, 300.0, -40.0], [0.0, 0.01, 0.3 + 120 * DEG]),
}
TOOL = ([20.0, -10.0, 80.0], [0.2, -0.1, 0.4])
NOISE = 0.005  # mm per coordinate
ROWS = 20


def _truth(layout):
    """True errors: random, except joint 1's d and offset (every session's base absorbs them,
    so the fit holds them at 0: see test_joint_1_gauges_are_held)."""
    dp = np.random.default_rng(1).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.3)
    dp[[layout.index("d1"), layout.index("theta1")]] = 0.0
    return dp


def _kinematic(layout, dp, base, tool):
    """Kinematic vector: the joint errors of ``dp``, the frames ``base``, ``tool`` ((xyz, rpy) each)."""
    p = layout.expand(np.where(layout.frame_mask, 0.0, dp))
    sl = kinematic_slices(layout.robot)
    p[sl.base], p[sl.tool] = np.r_[base[0], base[1]], np.r_[tool[0], tool[1]]
    return p


def write_session(path, layout, dp, frame, Q, rng, sigma_position, sigma_rotation=0.0):
    """A session CSV (pose columns x, y, z, rx, ry, rz) of the robot with errors ``dp`` measured in
    ``frame`` at joints ``Q``, with normal noise (per position coordinate, per rotation component)."""
    robot = layout.robot
    f = np.array([robot.joint_factor(i) for i in range(robot.n_joints)])
    T = fk(robot, Q, _kinematic(layout, dp, frame, TOOL))
    P = T[:, :3, 3] + sigma_position * rng.normal(size=(len(Q), 3))
    R = T[:, :3, :3]
    if sigma_rotation:
        R = R @ Rotation.from_rotvec(sigma_rotation * rng.normal(size=(len(Q), 3))).as_matrix()
    lines = [",".join([f"q{i}" for i in range(1, 7)] + ["x", "y", "z", "rx", "ry", "rz"])]
    lines += [",".join(repr(float(v)) for v in np.r_[q * f, p, r])
              for q, p, r in zip(Q, P, Rotation.from_matrix(R).as_rotvec())]
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture(scope="module")
def sessions_data(paper_robot, tmp_path_factory):
    """Three session CSVs (pose columns x, y, z, rx, ry, rz) and a campaign naming them."""
    robot = paper_robot
    folder = tmp_path_factory.mktemp("sessions")
    layout = ParameterLayout.for_robot(robot, base=True, tool=True)
    dp = _truth(layout)
    rng = np.random.default_rng(7)
    poses = uniform_poses(robot, 300, seed=5, margin=0.1)
    blocks = []
    for s, frame in FRAMES.items():
        Q = poses[rng.choice(len(poses), ROWS, replace=False)]
        write_session(folder / f"{s}.csv", layout, dp, frame, Q, rng, NOISE)
        blocks.append({"type": "position", "file": f"{s}.csv", "session": s})
    (folder / "campaign.yaml").write_text(yaml.safe_dump({"blocks": blocks}))
    return SimpleNamespace(folder=folder, layout=layout, dp=dp)


@pytest.fixture(scope="module")
def position_fit(sessions_data, paper_robot):
    problem = CampaignProblem(sessions_data.layout, load_campaign(sessions_data.folder / "campaign.yaml", paper_robot))
    result = fit_campaign(problem)
    return problem, result, session_report(problem, result.x)


def _change(frame_1, frame_s):
    """Distance of the two measurement frames' origins seen from the robot, angle between them."""
    (t1, r1), (ts, rs) = [(np.asarray(t), Rotation.from_euler("xyz", r).as_matrix()) for t, r in (frame_1, frame_s)]
    o1, os_ = -r1.T @ t1, -rs.T @ ts
    return np.linalg.norm(os_ - o1), np.arccos(np.clip((np.trace(r1 @ rs.T) - 1) / 2, -1, 1))


def test_every_session_frame_and_change_is_recovered(position_fit):
    problem, result, report = position_fit
    assert result.converged
    assert [s["name"] for s in report] == list(FRAMES)
    for s in report:
        xyz, rpy = FRAMES[s["name"]]
        got = frame_matrix(s["frames"]["base"]["xyz"], np.asarray(s["frames"]["base"]["rpy"]) * DEG)
        want = frame_matrix(xyz, rpy)
        assert np.linalg.norm(got[:3, 3] - want[:3, 3]) < 0.05
        assert Rotation.from_matrix(got[:3, :3] @ want[:3, :3].T).magnitude() < 2e-5
        assert s["change"]["tool"]["translation"] < 0.05   # one tool (its xyz absorbs d6 and a6: held at 0)
        assert s["change"]["tool"]["rotation"] is None      # positions do not see the tool's rotation
        assert {n for n in s["parameters"] if n.endswith(("tool_roll", "tool_pitch", "tool_yaw"))} == set(s["held"])
        d, a = _change(FRAMES["A"], FRAMES[s["name"]])
        assert abs(s["change"]["base"]["translation"] - d) < 0.05
        assert abs(s["change"]["base"]["rotation"] - a / DEG) < 2e-3
        assert s["residual"]["position"]["rms"] < 3 * NOISE and s["residual"]["rotation"] is None
    assert report[2]["change"]["base"]["rotation"] == pytest.approx(120.0, abs=0.01)
    assert 0.25 < report[1]["change"]["base"]["rotation"] < 0.35


def test_the_robot_errors_are_recovered(position_fit, sessions_data, paper_robot):
    """The calibrated robot predicts fresh poses in session A's frame to the noise level."""
    problem, result, _ = position_fit
    layout = sessions_data.layout
    Q = uniform_poses(paper_robot, 50, seed=11, margin=0.1)
    true = fk(paper_robot, Q, _kinematic(layout, sessions_data.dp, FRAMES["A"], TOOL))[:, :3, 3]
    got = fk(paper_robot, Q, layout.expand(problem.to_full(result.x)))[:, :3, 3]
    nominal = fk(paper_robot, Q, _kinematic(layout, 0 * sessions_data.dp, FRAMES["A"], TOOL))[:, :3, 3]
    assert np.sqrt(np.mean(np.sum((got - true) ** 2, axis=1))) < 0.02
    assert np.sqrt(np.mean(np.sum((nominal - true) ** 2, axis=1))) > 0.5


def test_joint_1_gauges_are_held_and_named_in_every_session(position_fit):
    problem, result, _ = position_fit
    words = result.gauges
    for s in FRAMES:
        assert any(w.startswith(f"session {s}: tool frame: only the tool point is measured") for w in words)
    assert any(w.startswith("joint 1 offset: a base rotation about z in every session") and
               "session_C_base_yaw" in w for w in words)
    assert any(w.startswith("joint 1 d: a base translation along z in every session") for w in words)
    held = {"d1", "theta1", "tool_roll", "session_B_tool_roll", "session_C_tool_yaw"}
    assert held <= set(result.redundant)
    z = problem.full(result.x)
    assert all(z[problem.names.index(n)] == problem.z_start[problem.names.index(n)] for n in held)
    assert result.parameters["theta1"] == 0.0 and result.parameters["d1"] == 0.0
    assert {"session_B_base_yaw", "session_C_base_x"} <= set(problem.variable_names)



def test_session_frame_std_is_in_the_file_unit(position_fit, paper_robot):
    """A further session's frame angles are reported like ``base_*`` (the robot file's deg): the
    same number of rows measures both frames about as well, so their std agree to a factor of a
    few, not 180/pi (a std left in rad)."""
    problem, result, _ = position_fit
    assert paper_robot.angle_unit == "deg"
    for angle in ("roll", "pitch", "yaw"):
        first, other = result.std[f"base_{angle}"], result.std[f"session_B_base_{angle}"]
        assert 0.2 < other / first < 5.0, angle
    assert 0.2 < result.std["session_B_base_x"] / result.std["base_x"] < 5.0  # lengths: mm both

def test_session_frame_jacobian_matches_finite_differences(position_fit):
    problem, result, _ = position_fit
    x = result.x + np.random.default_rng(2).normal(0, 1e-3, problem.n_x)
    _, J = problem.residual_and_jacobian(x)
    cols = [problem.variable_names.index(n) for n in ("session_B_base_x", "session_B_base_roll", "session_C_base_yaw",
                                                       "session_C_tool_z", "base_pitch", "a2")]
    for k in cols:
        h = 1e-6 * max(1.0, abs(x[k]))
        e = np.zeros_like(x)
        e[k] = h
        fd = (problem.residual(x + e) - problem.residual(x - e)) / (2 * h)
        assert np.allclose(J[:, k], fd, rtol=1e-6, atol=1e-6 * np.abs(J[:, k]).max()), problem.variable_names[k]
        assert np.abs(J[:, k]).max() > 0


def test_blocks_without_session_join_the_first_named(paper_robot):
    layout = ParameterLayout.for_robot(paper_robot, base=True)
    Y = np.random.default_rng(0).normal(size=(5, 3))
    blk = lambda spec: SimpleNamespace(spec=spec, type=measure_type("position"), Y=Y,  # noqa: E731
                                       weights=np.ones((5, 3)), entities=[], source="x.csv", index=0)
    campaign = SimpleNamespace(blocks=[blk({}), blk({"session": "day2"}), blk({"session": "day3"})],
                               kind="campaign file", path="c.yaml")
    plan = plan_sessions(layout, campaign, layout.n)
    assert plan.names == ("day2", "day3") and plan.of_block == (0, 0, 1)
    assert plan.extra_names[0] == "session_day3_base_x" and len(plan.extra_names) == 6
    with pytest.raises(ProblemError, match="need the base frame calibrated"):
        plan_sessions(ParameterLayout.for_robot(paper_robot), campaign, 0)


def test_identify_sessions_cli_pose_json(sessions_data, tmp_path, capsys):
    files = [str(sessions_data.folder / f"{s}.csv") for s in FRAMES]
    out = tmp_path / "cal.yaml"
    argv = ["identify", str(ROBOTS / "zhang2022_6r.yaml"), *files, "--sessions", "--tool", "--measure", "pose",
            "-o", str(out)]
    assert main(argv + ["--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["status"] == "converged" and doc["output"] == str(out) and doc["data"] == files
    assert [s["name"] for s in doc["sessions"]] == list(FRAMES)
    for s in doc["sessions"]:
        assert set(s) >= {"name", "files", "rows", "frames", "residual", "change", "parameters"}
        assert s["rows"] == ROWS and s["residual"]["rotation"]["rms"] < 1e-3   # deg
        assert s["change"]["tool"]["rotation"] < 2e-3   # one tool (its rpy absorbs theta6, alpha6: held at 0)
        d, a = _change(FRAMES["A"], FRAMES[s["name"]])
        assert abs(s["change"]["base"]["translation"] - d) < 0.05
        assert abs(s["change"]["base"]["rotation"] - a / DEG) < 2e-3
        assert s["change"]["tool"]["translation"] < 0.05
    assert doc["sessions"][1]["parameters"][0] == "session_B_base_x"
    assert not any("tool frame" in g for g in doc["gauges"])   # poses see every tool rotation
    cal = load_robot(out)
    assert np.allclose(cal.base.xyz, doc["sessions"][0]["frames"]["base"]["xyz"], atol=1e-9)
    assert "first session 'A'" in out.read_text() and "from sessions " in out.read_text()
    assert main(argv[:-2] + ["-o", str(tmp_path / "cal2.yaml")]) == 0
    text = capsys.readouterr().out
    assert "session" in text and "base turned (deg)" in text and "\nC " in text


@pytest.mark.slow  # draws four figures (matplotlib: seconds)
def test_identify_sessions_report(sessions_data, tmp_path, capsys):
    """``identify A.csv B.csv ... --sessions --report DIR``: the campaign report of the sessions."""
    files = [str(sessions_data.folder / f"{s}.csv") for s in FRAMES]
    rep = tmp_path / "rep"
    assert main(["identify", str(ROBOTS / "zhang2022_6r.yaml"), *files, "--sessions", "--tool", "-o",
                 str(tmp_path / "cal.yaml"), "--report", str(rep), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    text = (rep / "report.md").read_text()
    assert doc["report"]["report"] == str(rep / "report.md")
    assert "from sessions " in text and all(f"{s}.csv" in text.splitlines()[0] for s in FRAMES)
    assert [k for k in doc["std"] if k.startswith("session_B_base")] and all(f"| {k} |" in text for k in doc["std"])
    assert [ln.split("|")[2].strip() for ln in text.split("## Residuals per block")[1].splitlines()
            if ln.startswith("| ") and ln[2].isdigit()][: len(FRAMES)] == ["position"] * len(FRAMES)
