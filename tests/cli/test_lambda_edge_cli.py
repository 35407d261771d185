"""``identify --lambda cv`` when the data ask for less regularization than the default grid offers:
the grid is extended below 1e-4; a choice still at its bottom warns in the text and the JSON; a
campaign's GCV choice at the top of its (extended) path likewise."""
from __future__ import annotations

import json

import numpy as np
import pytest

from optcal.cli import main
from optcal.measures.simulate import simulate_campaign
from optcal.model.layout import ParameterLayout
from optcal.problem.lambda_choice import CV_GRID, EXTEND_DECADES
from tests.conftest import ROBOTS

from .test_identify_checks import FANUC, simulate, write

PHRASE = "lambda at the grid's lower end: the data ask for less regularization than the grid offers"


def _identify(capsys, tmp_path, csv, *extra):
    code = main(["identify", str(FANUC), str(csv), "-o", str(tmp_path / "c.yaml"), "--formulation", "regularized",
                 "--lambda", "cv", *extra])
    out, err = capsys.readouterr()
    assert code == 0, err
    return out, err


@pytest.mark.parametrize("sigma", [1e-4, 0.0])
def test_lambda_cv_extends_the_grid_and_warns_at_its_end(capsys, tmp_path, sigma):
    """0.3 mm joint errors: 1e-4 mm noise puts the optimum near (1e-4 / 0.3)^2 ~ 1e-7, below the
    default grid: chosen inside the extended grid, no warning; noise-free data keep asking for less
    down to the extension's end (1e-8): the choice is there and says so."""
    csv = write(tmp_path, "f.csv", simulate(m=24, seed=4, sigma_p=sigma)[0])
    out, err = _identify(capsys, tmp_path, csv, "--json")
    doc = json.loads(out)
    c = doc["lambda_cv"]
    grid = [s["lambda"] for s in c["scores"]]
    assert grid[-len(CV_GRID):] == list(CV_GRID) and len(grid) > len(CV_GRID)  # extended below 1e-4
    assert doc["lambda"] == c["lambda"] < CV_GRID[0]
    warned = [w for w in doc["warnings"] if PHRASE in w]
    if sigma:
        assert c["edge"] is None and c["lambda"] != grid[0] and not warned and PHRASE not in err
    else:
        assert c["edge"] == "lower" and c["lambda"] == grid[0] == pytest.approx(CV_GRID[0] / 10 ** EXTEND_DECADES)
        assert len(warned) == 1 and PHRASE in err
        text, _ = _identify(capsys, tmp_path, csv)  # (the warning of a second run in one process is deduplicated)
        assert f"lambda {c['lambda']:g} by 5-fold cross-validation" in text


def test_campaign_gcv_at_the_top_of_its_path_warns(paper_robot, tmp_path, capsys):
    """No joint errors, 0.05 mm noise on 12 positions: GCV keeps falling past s_max^2 and past the
    4 decades added above it (lambda -> infinity); the campaign JSON's warnings and stderr say so."""
    layout = ParameterLayout.for_robot(paper_robot)
    path, _ = simulate_campaign(layout, np.zeros(layout.n), [{"type": "position", "rows": 12}], tmp_path, seed=1,
                                noise=0.05)
    code = main(["identify", str(ROBOTS / "zhang2022_6r.yaml"), str(path), "-o", str(tmp_path / "c.yaml"),
                 "--formulation", "regularized", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    doc = json.loads(out)
    upper = "lambda at the grid's upper end: the data ask for more regularization than the grid offers"
    assert [w for w in doc["warnings"] if upper in w] and upper in err
    assert f"lambda {doc['lambda']:.3g}" in doc["warnings"][0]
