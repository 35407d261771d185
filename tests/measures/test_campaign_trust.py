"""``optcal identify ROBOT CAMPAIGN.yaml`` gets the checks a CSV of the same data gets (issue 22
item 1, docs/spec.md "identify exit status"): unit mix-ups (exit 2), a far-off start and residuals
far above the noise (exit 3, not written), implausible joint errors (a warning), and the CSV JSON's
keys."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest
import yaml

from optcal.cli import main
from optcal.measures.simulate import simulate_campaign
from optcal.model.layout import ParameterLayout
from tests.conftest import ROBOTS

ROBOT = str(ROBOTS / "zhang2022_6r.yaml")
CSV_KEYS = {"converged", "residual", "time_s", "trusted", "untrusted_reason", "written", "warnings"}


def small_errors(layout, seed=5):
    """Manufacturing-size errors (0.3 mm, 1 mrad) of ``layout`` ``(n,)``, frames 0."""
    dp = np.random.default_rng(seed).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.3)
    return np.where(layout.frame_mask, 0.0, dp)


def position_campaign(folder, robot, frames=None, noise=0.0, **block):
    """A 30-row position campaign of ``robot`` with small errors and the true ``frames``
    (``{name: value}``, internal units); ``block`` adds fields to the block (unit, sigma)."""
    layout = ParameterLayout.for_robot(robot, base=True, tool=True)
    dp = small_errors(layout)
    for name, value in (frames or {}).items():
        dp[layout.index(name)] = value
    path, _ = simulate_campaign(layout, dp, [{"type": "position", "rows": 30, **block}], folder, noise=noise, seed=3)
    return path


def identify(capsys, path, *options):
    out = path.parent / "cal.yaml"
    code = main(["identify", ROBOT, str(path), "-o", str(out), "--json", *options])
    captured = capsys.readouterr()
    return code, (json.loads(captured.out) if captured.out else None), captured.err, out


def test_a_good_campaign_has_the_csv_keys_and_is_trusted(paper_robot, tmp_path, capsys):
    code, doc, err, out = identify(capsys, position_campaign(tmp_path, paper_robot, noise=0.01, sigma=0.01))
    assert code == 0, err
    assert CSV_KEYS <= set(doc)
    assert doc["converged"] and doc["trusted"] and doc["untrusted_reason"] is None and doc["written"]
    assert out.is_file() and doc["warnings"] == [] and doc["time_s"] > 0
    assert 0.005 < doc["residual"]["rms"] < 0.03 and doc["residual"]["n"] == 30


def test_a_position_block_in_the_wrong_unit_is_one_line(paper_robot, tmp_path, capsys):
    """mm data declared ``unit: m``: 1000 times the model's spread, as the CSV path says (exit 2)."""
    path = position_campaign(tmp_path, paper_robot, unit="m")
    code, doc, err, out = identify(capsys, path, "--tool")
    assert code == 2 and doc is None and not out.exists()
    line = err.strip()
    assert "\n" not in line and "block 1 (position" in line and "times the model's" in line, err
    assert str(path) in line and "unit" in line


@pytest.mark.parametrize("case", ["distance", "known plane"])
def test_a_length_in_the_wrong_unit_is_one_line(paper_robot, tmp_path, capsys, case):
    """A distance's length, or a known plane's offset, in mm read as metres (``unit: m``)."""
    layout = ParameterLayout.for_robot(paper_robot)
    recipes = ([{"type": "pivot", "point": "s0", "rows": 6}, {"type": "pivot", "point": "s1", "rows": 6},
                {"type": "distance", "between": ["s0", "s1"]}] if case == "distance" else
               [{"type": "position", "rows": 20}, {"type": "plane", "known": True, "rows": 6}])
    path, _ = simulate_campaign(layout, small_errors(layout), recipes, tmp_path, seed=2)
    assert identify(capsys, path)[0] == 0
    doc = yaml.safe_load(path.read_text())
    doc["blocks"][-1]["unit"] = "m"
    path.write_text(yaml.safe_dump(doc))
    code, _, err, _ = identify(capsys, path)
    name = "distance" if case == "distance" else "plane"
    assert code == 2 and f"block {len(recipes)} ({name}" in err and "\n" not in err.strip(), err
    assert 900 < float(re.search(r"are (\S+) times the model's", err).group(1)) < 1100, err


def test_a_tracker_far_away_without_base_names_base(paper_robot, tmp_path, capsys):
    L = paper_robot.characteristic_length()
    path = position_campaign(tmp_path, paper_robot, {"base_x": 2.0 * L, "base_y": 0.5 * L})
    code, doc, err, out = identify(capsys, path, "--tool")
    assert code == 3 and not doc["trusted"] and not doc["written"] and not out.exists()
    assert "calibrate the measurement frame (--base)" in doc["untrusted_reason"], err
    assert "the nominal robot is" in err and "--keep-best" in err
    code, doc, err, out = identify(capsys, path, "--tool", "--base")
    assert code == 0 and doc["trusted"] and out.is_file(), err


def test_a_tool_the_joints_absorb_is_flagged_for_campaign_and_csv_alike(paper_robot, tmp_path, capsys):
    """A 150 mm probe, --tool omitted: the joints absorb it; the campaign warns as the CSV of the
    same rows does (no warning before). Implausible errors are a warning, not a refusal: real
    robots carry offsets of a few degrees."""
    path = position_campaign(tmp_path, paper_robot, {"tool_z": 150.0}, sigma=0.01)
    code, doc, err, out = identify(capsys, path)
    (big,) = [w for w in doc["warnings"] if w.startswith("implausible joint errors")]
    assert big in err and " mm" in big
    assert "implausible" not in (doc["untrusted_reason"] or "")
    csv = path.parent / yaml.safe_load(path.read_text())["blocks"][0]["file"]
    code_csv, doc_csv, err_csv, _ = identify(capsys, csv)
    assert any(w.startswith("implausible joint errors") for w in doc_csv["warnings"]), err_csv
    assert "implausible" not in (doc_csv.get("untrusted_reason") or "")


@pytest.mark.parametrize("stated", [True, False])
def test_residuals_far_above_the_noise_are_untrusted(paper_robot, tmp_path, capsys, stated):
    """1 mm noise against a stated sigma of 0.01 mm (or, with none stated, 20 mm noise: above 1 %
    of the robot's length): the CSV path calls such a fit local_minimum; a campaign says so too."""
    block = {"sigma": 0.01} if stated else {}
    path = position_campaign(tmp_path, paper_robot, noise=1.0 if stated else 20.0, **block)
    code, doc, err, _ = identify(capsys, path)
    assert code == 3 and not doc["trusted"], err
    far = [w for w in doc["warnings"] if w.startswith("residuals far above")]
    assert far and "block 1 (position)" in far[0] and far[0] in doc["untrusted_reason"], doc["warnings"]
    assert ("stated sigma" in far[0]) == stated


def test_no_redundancy_is_a_warning(paper_robot, tmp_path, capsys):
    """Two positions (6 rows) for 6 identifiable parameters: an exact fit that checks nothing
    (:func:`optcal.problem.plausibility.redundancy_warning`, which a campaign's warnings call too);
    one parameter fewer leaves a redundancy and no such warning."""
    layout = ParameterLayout.for_robot(paper_robot)
    path, _ = simulate_campaign(layout, small_errors(layout), [{"type": "position", "rows": 2}], tmp_path, seed=4)
    csv = path.parent / yaml.safe_load(path.read_text())["blocks"][0]["file"]
    code, doc, err, _ = identify(capsys, csv, "--params", "theta1,theta2,theta3,a2,a3,alpha2")
    (note,) = [w for w in doc["warnings"] if w.startswith("no redundancy: 6 data rows for 6 unknowns")]
    assert note in err and doc["residual"]["rms"] < 1e-6, doc["warnings"]
    code, doc, _, _ = identify(capsys, csv, "--params", "theta1,theta2,theta3,a2,a3")
    assert not any(w.startswith("no redundancy") for w in doc["warnings"]) and doc["residual"]["rms"] > 1e-3
