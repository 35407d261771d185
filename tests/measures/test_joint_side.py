"""Joint side per session (``joint_side: motor | link``, docs/spec.md "Joint side"): a series elastic
arm read on the motor side in one session and on the link side in another.

The truth is simulated with the numpy forward kinematics (:mod:`optcal.kinematics.vectorized`) of
the TIAGo Pro arm URDF (torso and arm joints 1-5) with known offsets and compliances: the motor-side readings lack the
deflection ``compliance x tau``, the link-side readings are the deflected angles themselves, read
by encoders with other zeros. One fit of both sessions must recover the compliances from the motor
side, apply none on the link side and find the link encoders' offsets; declaring both motor-side
must not fit.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from optcal.cli import main
from optcal.errors import ProblemError
from optcal.kinematics.sampling import uniform_poses
from optcal.kinematics.vectorized import fk
from optcal.measures.campaign import load_campaign
from optcal.measures.fit import fit_campaign
from optcal.measures.problem import CampaignProblem
from optcal.measures.joint_sides import side_offset_parameter
from optcal.measures.sessions import session_report
from optcal.model import load_robot
from optcal.model.joint_terms import parse_joint_side, with_joint_terms
from optcal.model.layout import ParameterLayout, kinematic_slices

REAL = Path(__file__).resolve().parents[2] / "problems" / "data" / "real"
URDF = REAL / "tiago_pro_mocap" / "tiago_pro_right_arm.urdf"
CHAIN = "base_footprint:arm_right_5_link"  # torso + arm joints 1-5: a short chain, quick to build
TRUE = {"arm_right_1_joint.compliance": 1.2e-3, "arm_right_2_joint.compliance": 0.8e-3,
        "arm_right_3_joint.compliance": 1.0e-3, "arm_right_4_joint.compliance": 0.7e-3,
        "arm_right_2_joint.offset": 0.01, "arm_right_4_joint.offset": -0.006}
ZERO = {"arm_right_1_joint.offset": 0.02, "arm_right_3_joint.offset": -0.01}
"""Link encoders' zeros relative to the motor encoders' (rad): the link session's own offsets."""
BASES = {"M": ([0.3, -0.2, 0.05], [0.01, -0.02, 0.4]), "L": ([0.32, -0.19, 0.06], [0.015, -0.02, 0.41])}
TOOL = [0.01, -0.005, 0.14]
NOISE = 1e-5  # m per coordinate
PARAMS = "offsets," + ",".join(f"arm_right_{k}_joint.compliance" for k in range(1, 5))


@pytest.fixture(scope="module")
def robot():
    return with_joint_terms(load_robot(URDF, CHAIN), {"compliance"})


def _write(folder, robot, sides, rows=40):
    """Session CSVs M (motor-side readings) and L (link-side readings) and a campaign of them with
    the joint sides ``sides`` (``{'M': side, 'L': side}``) declared; returns the campaign path."""
    layout = ParameterLayout.for_robot(robot, base=True, tool=True)
    dp = np.zeros(layout.n)
    for name, value in TRUE.items():
        dp[layout.index(name)] = value
    rng = np.random.default_rng(3)
    sl = kinematic_slices(robot)
    blocks = []
    for k, (s, (xyz, rpy)) in enumerate(BASES.items()):
        Q = uniform_poses(robot, rows, seed=20 + k, margin=0.1)
        link = np.array([s == "L" and n.endswith(".compliance") for n in layout.names])
        truth = np.where(link, 0.0, dp)  # a link-side reading holds the deflection already
        for name, value in ZERO.items():
            truth[layout.index(name)] += value if s == "L" else 0.0  # ... and its encoder another zero
        p = layout.expand(truth)
        p[sl.base], p[sl.tool] = np.r_[xyz, rpy], np.r_[TOOL, 0.0, 0.0, 0.0]
        P = fk(robot, Q, p)[:, :3, 3] + NOISE * rng.normal(size=(rows, 3))
        lines = [",".join([f"q{i}" for i in range(1, robot.n_joints + 1)] + ["x", "y", "z"])]
        lines += [",".join(repr(float(v)) for v in np.r_[q, x]) for q, x in zip(Q, P)]
        (folder / f"{s}.csv").write_text("\n".join(lines) + "\n")
        block = {"type": "position", "file": f"{s}.csv", "session": s}
        if sides[s] is not None:
            block["joint_side"] = sides[s]
        blocks.append(block)
    (folder / "campaign.yaml").write_text(yaml.safe_dump({"blocks": blocks}))
    return folder / "campaign.yaml"


def _fit(robot, path):
    layout = ParameterLayout.for_robot(robot, base=True, tool=True).select(PARAMS)
    problem = CampaignProblem(layout, load_campaign(path, robot))
    return problem, fit_campaign(problem, options={"max_iter": 50})


def test_motor_side_compliance_recovered_link_side_gets_none(robot, tmp_path):
    problem, res = _fit(robot, _write(tmp_path, robot, {"M": "motor", "L": "link"}))
    assert problem.sessions.sides == ("motor", "link")
    for name, value in TRUE.items():
        assert res.parameters[name] == pytest.approx(value, abs=2e-5), name
    report = session_report(problem, res.x)
    assert [r["joint_side"] for r in report] == ["motor", "link"] and report[0]["joint_offsets"] == {}
    for name in ("arm_right_1_joint.offset", "arm_right_2_joint.offset", "arm_right_3_joint.offset"):
        own = res.z[problem.names.index(side_offset_parameter("link", name))]  # the link encoders' offsets
        assert own == pytest.approx(TRUE.get(name, 0.0) + ZERO.get(name, 0.0), abs=2e-5), name
        assert report[1]["joint_offsets"]["link_" + name] == pytest.approx(own)
    assert max(b["rms"] for b in res.blocks) < 5 * NOISE * np.sqrt(3)  # both sessions fitted to the noise
    # a compliance is scaled like an angle (1/L), as in a CSV problem: the same condition number
    comp = [problem.names.index(n) for n in TRUE if n.endswith(".compliance")]
    assert np.allclose(problem.full_column_scales[comp], 1.0 / robot.characteristic_length())
    assert np.array_equal(problem.full_column_scales[: problem.layout.n], problem.layout.column_scales())


def test_both_declared_motor_cannot_fit_the_link_session(robot, tmp_path):
    _, res = _fit(robot, _write(tmp_path, robot, {"M": None, "L": None}))  # default: motor side
    assert max(b["rms"] for b in res.blocks) > 50 * NOISE * np.sqrt(3)


def test_link_side_only_determines_no_compliance(robot, tmp_path):
    path = _write(tmp_path, robot, {"M": "link", "L": "link"})
    problem, res = _fit(robot, path)
    held = set(res.redundant)
    assert {n for n in problem.names if n.endswith(".compliance")} <= held  # no column: held at 0
    assert all(res.parameters[n] == 0.0 for n in TRUE if n.endswith(".compliance"))


def test_bad_joint_side(robot, tmp_path):
    path = _write(tmp_path, robot, {"M": "motor", "L": "encoder"})
    with pytest.raises(ProblemError, match=r"block 2 \(position\), field 'joint_side': expected motor or link"):
        load_campaign(path, robot)
    doc = yaml.safe_load(path.read_text())
    doc["blocks"].append({"type": "position", "file": "M.csv", "session": "M", "joint_side": "link"})
    path.write_text(yaml.safe_dump(doc))
    doc["blocks"][1]["joint_side"] = "link"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ProblemError, match=r"block 3 \(position\), field 'joint_side': session 'M' has motor"):
        CampaignProblem(ParameterLayout.for_robot(robot, base=True, tool=True).select(PARAMS),
                        load_campaign(path, robot))
    with pytest.raises(ProblemError, match=r"field 'x': expected motor or link"):
        parse_joint_side("both", "field 'x'")


def test_identify_sessions_with_joint_sides(robot, tmp_path, capsys):
    _write(tmp_path, robot, {"M": None, "L": None})
    files = [str(tmp_path / "M.csv"), str(tmp_path / "L.csv")]
    base = ["identify", str(URDF), *files, "--sessions", "--tool", "--chain", CHAIN, "--params", PARAMS]
    code = main([*base, "--joint-side", "motor,link", "-o", str(tmp_path / "cal.yaml"), "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0, doc["status"]
    for name, value in TRUE.items():
        assert doc["parameters"][name] == pytest.approx(value, abs=2e-5), name
    for bad, fragment in ((["--joint-side", "motor,encoder"], "option --joint-side: expected motor or link"),
                          (["--joint-side", "motor,link,link"], "option --joint-side: expected one joint side")):
        assert main([*base, *bad, "-o", str(tmp_path / "bad.yaml")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and fragment in err[0], err
    assert main(["identify", str(URDF), files[0], "--chain", CHAIN, "--joint-side", "link",
                 "-o", str(tmp_path / "bad.yaml")]) == 2
    assert "option --joint-side: needs --sessions" in capsys.readouterr().err
    assert not (tmp_path / "bad.yaml").exists()
