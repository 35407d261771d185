"""What a campaign's numbers say when its data cannot say much: an unknown plane its rows do not
span, a gauge named twice, no redundancy, block residuals with missing cells."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from optcal import load_robot
from optcal.cli import main
from optcal.kinematics import kinematics_for
from optcal.measurement_types import plane
from optcal.measures.campaign import load_campaign
from optcal.measures.fit import block_statistics
from optcal.measures.problem import CampaignProblem
from optcal.model.layout import ParameterLayout
from tests.conftest import BAD_INPUTS, ROBOTS

CASES = Path(__file__).parent / "cases"
GRID = np.array([[x, y, 0.0] for x in (0, 100, 200) for y in (0, 50)]) + [300.0, -200.0, 500.0]


def test_span_defect_tells_a_line_and_a_point_from_a_plane():
    assert plane.span_defect(GRID) is None
    line = np.outer(np.linspace(-1, 1, 6), [0.6, 0.8, 0.0]) * 100 + [300.0, -200.0, 500.0]
    assert plane.span_defect(line) == "on one line"
    assert plane.span_defect(np.tile(GRID[:1], (6, 1))) == "all at one point"
    narrow = line + np.outer([0, 1, 0, 1, 0, 1], [0.8, -0.6, 0.0]) * 0.01  # 10 um off the line: a plane
    assert plane.span_defect(narrow) is None


def test_a_gauge_named_twice_is_listed_once(tmp_path, monkeypatch):
    """Eight rows of a plane on one line (kr5, tool calibrated) once named 'plane offset vs tool
    length' twice; with the span check bypassed each wording is one gauge of every direction."""
    monkeypatch.setattr(plane, "span_defect", lambda points: None, raising=False)
    (tmp_path / "line.csv").write_text((CASES / "plane_line_kr5.csv").read_text())
    (tmp_path / "c.yaml").write_text("blocks:\n  - {type: plane, plane: table, file: line.csv}\n")
    robot = load_robot(ROBOTS / "kuka_kr5.yaml")
    layout = ParameterLayout.for_robot(robot, tool=True)
    g = CampaignProblem(layout, load_campaign(tmp_path / "c.yaml", robot)).gauges
    words = [x.words for x in g.named]
    assert len(words) == len(set(words)), [w for w in words if words.count(w) > 1]
    assert sum(x.vectors.shape[1] for x in g.named) == len(g.names) - g.rank
    assert any(w.startswith("plane offset vs tool length") for w in words)


def _nominal_position_csv(path, robot, rows, blank=(), off=1.0):
    """Joint rows and the nominal tool points (+ ``off`` times the row number, mm, on x), cells of columns
    ``blank`` empty."""
    layout = ParameterLayout.for_robot(robot)
    Q = np.radians(np.array([[10, 20, -30, 40, -50, 60]]) + 7.0 * np.arange(rows)[:, None] * [1, -1, 1, 1, -1, 1])
    P = kinematics_for(layout).positions(Q, layout.expand(np.zeros(layout.n))) + np.outer(off * np.arange(1, rows + 1), [1.0, 0.0, 0.0])
    lines = ["q1,q2,q3,q4,q5,q6,x,y,z"]
    for q, p in zip(np.degrees(Q), P):
        cells = [repr(float(v)) for v in q] + ["" if c in blank else repr(float(v)) for c, v in zip("xyz", p)]
        lines.append(",".join(cells))
    path.write_text("\n".join(lines) + "\n")


def test_no_redundancy_is_a_warning_in_text_and_json(tmp_path, capsys, paper_robot):
    """One tracker row (3 readings) for 3 unknowns: the fit reproduces any data exactly."""
    _nominal_position_csv(tmp_path / "one.csv", paper_robot, 1, off=0.0)  # exact: no orbit of r to project out
    (tmp_path / "c.yaml").write_text("blocks:\n  - {type: position, file: one.csv}\n")
    argv = ["identify", str(ROBOTS / "zhang2022_6r.yaml"), str(tmp_path / "c.yaml"), "--params", "d1,a1,theta1",
            "-o", str(tmp_path / "cal.yaml")]
    assert main(argv) == 0
    assert "warning: no redundancy: 3 readings for 3 identifiable unknowns" in capsys.readouterr().err
    assert main(argv + ["--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["analysis"]["rank"] == 3 and len(doc["warnings"]) == 1
    assert doc["warnings"][0].startswith("no redundancy: 3 readings for 3 identifiable unknowns")
    _nominal_position_csv(tmp_path / "one.csv", paper_robot, 2, off=0.0)   # 6 readings: redundancy 3, no warning
    assert main(argv + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out)["warnings"] == []


@pytest.mark.parametrize("blank_rows", [6, 3])
def test_block_rms_counts_the_cells_that_exist(tmp_path, paper_robot, blank_rows):
    """z missing in every row (it was reported as rms 0) or in half the rows (it was the rms of the
    complete rows only): every row counts with the norm of the cells it has."""
    _nominal_position_csv(tmp_path / "a.csv", paper_robot, 6, blank="z")
    _nominal_position_csv(tmp_path / "b.csv", paper_robot, 6)
    text = (tmp_path / "b.csv").read_text().splitlines()
    (tmp_path / "p.csv").write_text("\n".join((tmp_path / "a.csv").read_text().splitlines()[: blank_rows + 1]
                                              + text[blank_rows + 1:]) + "\n")
    (tmp_path / "c.yaml").write_text("blocks:\n  - {type: position, file: p.csv, missing: allowed}\n")
    problem = CampaignProblem(ParameterLayout.for_robot(paper_robot), load_campaign(tmp_path / "c.yaml", paper_robot))
    x = problem.x0
    r, w = problem.raw_residuals(x)[0], problem.campaign.blocks[0].weights
    e = np.sqrt(np.sum(np.where(w > 0, r, 0.0) ** 2, axis=1))
    assert np.all(e > 0.5)   # 1 mm off on x times the row number
    stats = block_statistics(problem, x)[0]
    assert stats["rms"] == pytest.approx(np.sqrt(np.mean(e ** 2)), rel=1e-12)
    assert stats["max"] == pytest.approx(np.max(e), rel=1e-12)


@pytest.mark.parametrize("bad,words", [("duplicated_key.yaml", "line 3: malformed YAML (duplicated key 'point')"),
                                       ("empty.yaml", "not a campaign file (an empty file")])
def test_validate_campaign_that_cannot_be_read_is_its_own_line(tmp_path, capsys, bad, words):
    """``--validate OTHER.yaml`` is sniffed like the data (it was 'a robot file, arguments swapped?')."""
    folder = BAD_INPUTS / "campaigns"
    argv = ["identify", str(BAD_INPUTS / "good" / "robot.yaml"), str(folder / "pivot_one_row.yaml"),
            "--validate", str(folder / bad), "-o", str(tmp_path / "cal.yaml")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and f"campaign file '{folder / bad}'" in err and words in err, err
