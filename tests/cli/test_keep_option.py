"""``--keep NAME,...`` (identify, analyze) and ``keep:`` (problem files): which of two redundant
parameters is kept (issue 11 item 3). Default: the base/tool frames keep what they share with a
joint; the option overrides; bad names exit 2 with one line naming the name."""
from __future__ import annotations

import json

import pytest
import yaml

from optcal.cli import main
from optcal.errors import ProblemError
from optcal.study.schema import load_problem

from ..conftest import REPO

GOOD = REPO / "tests" / "bad_inputs" / "good"
UR10E = REPO / "yaml_robots" / "ur10e.yaml"


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_analyze_default_keeps_the_frames_and_keep_overrides(capsys):
    code, out, err = _run(capsys, "analyze", UR10E, "--base", "--tool", "--measure", "pose", "--poses", "60", "--json")
    assert code == 0, err
    default = json.loads(out)
    assert {"d1", "theta1", "d6", "theta6"} <= set(default["redundant"])
    assert not {"base_z", "base_yaw", "tool_z", "tool_yaw"} & set(default["redundant"])
    code, out, err = _run(capsys, "analyze", UR10E, "--base", "--tool", "--measure", "pose", "--poses", "60",
                          "--keep", "d1,theta1", "--json")
    assert code == 0, err
    kept = json.loads(out)
    assert {"base_z", "base_yaw"} <= set(kept["redundant"]) and not {"d1", "theta1"} & set(kept["redundant"])
    assert kept["rank"] == default["rank"]


def test_paper_robot_analysis_unchanged_by_the_frame_preference(capsys):
    """Without frames the preference is the paper's (d2 redundant with d3, eq. 42)."""
    code, out, err = _run(capsys, "analyze", REPO / "yaml_robots" / "zhang2022_6r.yaml", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert "d2" in doc["redundant"] and "d3" in doc["identifiable"]
    assert doc["combinations"]["d3"] == {"d3": 1.0, "d2": 1.0}


def test_identify_keep_changes_the_variables(capsys, tmp_path):
    base = ["identify", GOOD / "robot.yaml", GOOD / "data.csv", "--base", "--json"]
    code, out, err = _run(capsys, *base, "-o", tmp_path / "a.yaml")
    assert code == 0, err
    default = json.loads(out)["analysis"]
    code, out, err = _run(capsys, *base, "-o", tmp_path / "b.yaml", "--keep", "d1,theta1")
    assert code == 0, err
    kept = json.loads(out)["analysis"]
    assert "d1" in default["redundant"] and "d1" in kept["identifiable"]
    assert "base_z" in default["identifiable"] and "base_z" in kept["redundant"]
    assert kept["rank"] == default["rank"]


@pytest.mark.parametrize("command", ["identify", "analyze"])
@pytest.mark.parametrize("value, fragment", [
    ("d1,d99", "option --keep: unknown parameter 'd99' (known: d1, theta1"),
    ("base_x", "option --keep: unknown parameter 'base_x'"),          # no --base: not a parameter
    ("d1,,d2", "option --keep: expected NAME,... (comma-separated parameter names), got 'd1,,d2'"),
])
def test_bad_keep_exits_2_one_line(capsys, tmp_path, command, value, fragment):
    out_yaml = tmp_path / "cal.yaml"
    if command == "identify":
        argv = ["identify", GOOD / "robot.yaml", GOOD / "data.csv", "-o", out_yaml, "--keep", value]
    else:
        argv = ["analyze", GOOD / "robot.yaml", "--poses", "30", "--keep", value]
    code, out, err = _run(capsys, *argv)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], err
    assert not out_yaml.exists()


def test_problem_file_keep(tmp_path):
    doc = yaml.safe_load((GOOD / "problem.yaml").read_text())
    doc["robot"] = str(GOOD / "robot.yaml")
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump({**doc, "keep": ["d1"]}))
    assert load_problem(path).keep == ("d1",)
    for value, fragment in [(["d1", "q7"], "field 'keep[1]': unknown parameter 'q7' (known: d1,"),
                            ("d1", "field 'keep': expected a non-empty list of parameter names")]:
        path.write_text(yaml.safe_dump({**doc, "keep": value}))
        with pytest.raises(ProblemError) as exc:
            load_problem(path)
        assert str(exc.value).startswith(f"problem file '{path}', ") and fragment in str(exc.value)
        assert "\n" not in str(exc.value)
