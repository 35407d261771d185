"""info / analyze / design on a URDF robot (issue 15 item 1): the same commands, the same JSON."""
from __future__ import annotations

import json

from optcal.cli import main

from ..conftest import SHARED_REAL

UR10 = str(SHARED_REAL / "ur10_camera" / "ur10_robot.urdf")
TIAGO = str(SHARED_REAL / "tiago_mocap" / "tiago_48_schunk.urdf")


def _json(capsys, argv):
    assert main(argv + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_info_urdf(capsys):
    out = _json(capsys, ["info", TIAGO, "--chain", "base_footprint:arm_7_link"])
    assert out["convention"] == "urdf" and out["chain"] == {"base_link": "base_footprint", "tip_link": "arm_7_link"}
    assert out["joints"][0]["name"] == "torso_lift_joint" and out["joints"][0]["type"] == "prismatic"
    assert out["n_parameters"] == 8 * 7 and out["parameters"][-1] == "arm_7_joint.offset"


def test_analyze_urdf_numeric_only(capsys):
    out = _json(capsys, ["analyze", UR10, "--chain", "base_link:wrist_3_link", "--measure", "pose", "--base",
                         "--tool", "--poses", "80"])
    assert out["analytic"]["covered"] is False and out["agree"] is None
    assert out["analytic"]["notes"] == ["analytic rules: not applicable (URDF)"]
    assert out["rank"] == 30 == out["completeness"]["expected"] and out["completeness"]["complete"]
    assert len(out["identifiable"]) + len(out["redundant"]) == len(out["parameters"]) == 54
    # the base frame is kept, the first joint origin's matching parameters absorbed into it
    assert {"base_x", "base_y", "base_roll", "base_pitch"} <= set(out["identifiable"])
    main(["analyze", UR10, "--chain", "base_link:wrist_3_link", "--poses", "60"])
    assert "analytic rules: not applicable (URDF)" in capsys.readouterr().out


def test_design_urdf(tmp_path, capsys):
    out_csv = tmp_path / "poses.csv"
    out = _json(capsys, ["design", TIAGO, "--chain", "base_footprint:wrist_ft_tool_link", "--count", "30",
                         "--candidates", "300", "--base", "--tool", "-o", str(out_csv)])
    assert out["count"] == 30 and out["selected"]["O1"] > out["random"]["median"]["O1"]
    header = out_csv.read_text().splitlines()[0].split(",")
    assert header == [f"q{i}" for i in range(1, 9)]
