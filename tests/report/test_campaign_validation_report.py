"""``identify CAMPAIGN.yaml --report DIR --validate OTHER``: the campaign report's held-out section
holds the JSON ``validation``'s numbers (per-block and per-observation errors, the CSV report's
summary line; with the CSV form's rows, the 95 % ellipsoid coverage)."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest

from optcal.cli import main
from optcal.measures.campaign import load_campaign
from optcal.measures.fit import fit_campaign
from optcal.measures.problem import CampaignProblem
from optcal.measures.simulate import simulate_campaign
from optcal.measures.validation import validate_on_campaign
from optcal.model.layout import ParameterLayout
from optcal.problem.prediction import HeldOutPrediction
from optcal.report.campaign_report import campaign_validation_lines, render_campaign_report, report_parts
from optcal.report.calibration import DisplayUnits
from tests.conftest import ROBOTS

BLOCKS = [{"type": "pivot", "point": "s0", "rows": 8}, {"type": "pivot", "point": "s1", "rows": 8},
          {"type": "distance", "between": ["s0", "s1"]}, {"type": "plane", "plane": "table", "rows": 8}]


@pytest.fixture(scope="module")
def campaigns(paper_robot, tmp_path_factory):
    """A calibration campaign and a validation campaign of the same robot errors (other sockets' rows)."""
    layout = ParameterLayout.for_robot(paper_robot)
    dp = np.random.default_rng(7).normal(0, 1, layout.n) * np.where(layout.angle_mask, 1e-3, 0.3)
    train, _ = simulate_campaign(layout, dp, BLOCKS, tmp_path_factory.mktemp("train"), seed=3)
    held, _ = simulate_campaign(layout, dp, BLOCKS[:2], tmp_path_factory.mktemp("held"), seed=4)
    return train, held


def _section(text):
    return text.split("## Held-out validation", 1)[1].split("## Figures", 1)[0]


def _decimals(cell: str) -> int:
    return len(cell.split(".")[1]) if "." in cell else 0


def _close(cell: str, value: float):
    assert float(cell) == pytest.approx(value, rel=0.02, abs=1.5 * 10 ** -_decimals(cell))


def test_campaign_report_has_the_validation_numbers(campaigns, paper_robot):
    train, held = campaigns
    problem = CampaignProblem(ParameterLayout.for_robot(paper_robot), load_campaign(train, paper_robot))
    result = fit_campaign(problem)
    validation = json.loads(json.dumps(validate_on_campaign(paper_robot, result.calibrated_robot(),
                                                            load_campaign(held, paper_robot))))
    before, after, units, punits = report_parts(problem, result)
    text = render_campaign_report(problem, result, "c.yaml", before, after, [], units, punits, validation)
    assert "## Held-out validation" not in render_campaign_report(problem, result, "c.yaml", before, after, [],
                                                                  units, punits)
    section = _section(text)
    cal, nom = validation["calibrated"]["blocks"], validation["nominal"]["blocks"]
    e = np.concatenate([b["errors"] for b in cal])
    assert [len(b["errors"]) for b in cal] == [8, 8]  # one error per held-out observation
    m = re.search(r"(\d+) held-out observations \(calibrated robot\): position error RMS ([\d.]+) (\w+), max "
                  r"([\d.]+) (\w+)\.", section)
    assert m and int(m.group(1)) == e.size and m.group(3) == units.length_unit
    _close(m.group(2), np.sqrt(np.mean(e ** 2)) * units.length)
    _close(m.group(4), e.max() * units.length)
    rows = [[c.strip() for c in r.strip("|").split("|")] for r in section.splitlines() if r.startswith("|")][2:]
    assert [int(r[0]) for r in rows] == [b["block"] for b in cal] and [r[1] for r in rows] == ["pivot", "pivot"]
    for r, a, c in zip(rows, nom, cal):
        assert int(r[2]) == c["rows"]
        _close(r[3], a["rms"] * units.length)
        _close(r[4], c["rms"] * units.length)
        _close(r[5], c["max"] * units.length)
        assert float(r[4]) < float(r[3])  # the calibrated robot predicts the held-out sockets better
    assert "ellipsoid" not in section  # the campaign's validation carries no predicted covariance


def test_campaign_validation_section_shows_coverage_when_the_json_carries_it():
    """The CSV form's ``rows`` / ``coverage``: the CSV report's coverage sentence, its numbers."""
    rng = np.random.default_rng(0)
    pred = HeldOutPrediction(rng.normal(0, 0.1, (12, 3)), np.tile(0.01 * np.eye(3), (12, 1, 1)))
    s = pred.summary()
    block = {"block": 1, "type": "position", "rows": 12, "rms": 0.2, "max": 0.3,
             "errors": np.linalg.norm(pred.errors, axis=1).tolist()}
    validation = {"campaign": "v.csv", "held": "the robot", "coverage": s, "rows": pred.rows(),
                  "nominal": {"status": "converged", "blocks": [block]},
                  "calibrated": {"status": "converged", "blocks": [block]}}
    text = "\n".join(campaign_validation_lines(validation, DisplayUnits(1.0, "mm", 1.0, "deg")))
    assert f"{s['inside_95']} of 12 (" in text and f"e^T C^-1 e <= {s['radius_95']:.3f}, Gaussian" in text
    assert re.search(r"mean e\^T C\^-1 e / 3 = ([\d.]+)", text).group(1) == f"{s['mean_nees_per_dof']:.3f}"


@pytest.mark.slow  # draws the report's figures (matplotlib: seconds)
def test_identify_campaign_validate_report(campaigns, tmp_path, capsys):
    train, held = campaigns
    rep = tmp_path / "rep"
    assert main(["identify", str(ROBOTS / "zhang2022_6r.yaml"), str(train), "-o", str(tmp_path / "cal.yaml"),
                 "--report", str(rep), "--validate", str(held), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    text = (rep / "report.md").read_text()
    section = _section(text)
    n = sum(len(b["errors"]) for b in doc["validation"]["calibrated"]["blocks"])
    assert f"{n} held-out observations" in section and "figures/validation_per_row.png" in text
    assert (rep / "figures" / "validation_per_row.png").stat().st_size > 2000
