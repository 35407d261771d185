"""``optcal run``: outputs, JSON, figures (valid PNGs), report tables, bad input exit 2."""
from __future__ import annotations

import json

import pytest

from optcal.cli import main

from ..study.test_schema import write_problem

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run_output(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    problem = write_problem(d, trials=5, grid=[{"formulation": "full", "solver": "paper"},
                                               {"formulation": "reduced", "solver": "gauss-newton"},
                                               {"formulation": "regularized", "lambda": [1e-6, 1e-2],
                                                "solver": "gauss-newton"}])
    out = d / "out"
    return problem, out, main(["run", str(problem), "-o", str(out), "--workers", "1", "--json"])


def test_run_writes_results_report_and_figures(run_output, capsys):
    problem, out, code = run_output
    assert code == 0
    for name in ("results.json", "timings.json", "report.md"):
        assert (out / name).is_file()
    figures = sorted(p.name for p in (out / "figures").glob("*.png"))
    for name in ("error_vs_iteration.png", "error_per_sample.png", "error_spatial.png", "singular_values.png",
                 "solver_time_accuracy.png", "lambda_path.png", "monte_carlo.png"):
        assert name in figures


def test_figures_are_valid_pngs(run_output):
    import matplotlib.image

    _, out, _ = run_output
    for path in (out / "figures").glob("*.png"):
        data = path.read_bytes()
        assert data[:8] == PNG_MAGIC, path.name
        img = matplotlib.image.imread(path)
        assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100, path.name


def test_results_json_follows_the_spec(run_output):
    _, out, _ = run_output
    res = json.loads((out / "results.json").read_text())
    assert res["optcal_version"] and res["versions"]["numpy"] and res["seeds"]["seed"] == 7
    labels = [e["label"] for e in res["entries"]]
    assert labels == ["full/paper", "reduced/gauss-newton",
                      "regularized(lambda=1e-06)/gauss-newton", "regularized(lambda=0.01)/gauss-newton"]
    for e in res["entries"]:
        for key in ("mean", "max", "rms"):
            assert e["before"][key] > e["after"][key] > 0
        assert e["after"]["stats"]["mean"]["n"] == 5
        assert set(e["after"]["stats"]["mean"]) >= {"mean", "std", "p5", "p50", "p95"}
        assert len(e["history"]["trial0"]) == e["iterations"]["min"] + 1 or e["iterations"]["n"] == 5
        assert set(e["parameters"]["trial0"]) == set(res["parameters"])
    assert res["combinations"]["d3"] == {"d3": 1.0, "d2": 1.0}


def test_report_has_paper_style_tables(run_output):
    _, out, _ = run_output
    text = (out / "report.md").read_text()
    assert "## Identified parameters (paper Tables 4-5)" in text
    assert "| d2 (redundant) | mm |" in text
    assert "d3~ = d3 + d2" in text
    assert "![error_spatial.png](figures/error_spatial.png)" in text
    assert "optcal 0." in text and "| numpy |" in text


def test_json_summary_on_stdout(tmp_path, capsys):
    problem = write_problem(tmp_path, trials=2, report={"figures": False})
    out = tmp_path / "o"
    assert main(["run", str(problem), "-o", str(out), "--workers", "1", "--trials", "1", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["trials"] == 1 and obj["entries"][0]["label"] == "reduced/gauss-newton"
    assert obj["entries"][0]["after"]["mean"] < 0.5
    # --resume with more trials runs only the new one
    assert main(["run", str(problem), "-o", str(out), "--workers", "1", "--resume", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["trials"] == 2
    assert json.loads((out / "timings.json").read_text())["trials_run"] == 1
    assert not (out / "figures").exists()


def test_bad_problem_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys):
    problem = write_problem(tmp_path, trials=-1)
    out = tmp_path / "never"
    assert main(["run", str(problem), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"optcal: error: problem file '{problem}', field 'trials': expected an integer from 1 to 100000, got -1"
    assert not out.exists()
    assert main(["run", str(tmp_path / "absent.yaml"), "-o", str(out)]) == 2
    assert "file not found" in capsys.readouterr().err
    good = write_problem(tmp_path, name="good.yaml")
    assert main(["run", str(good), "-o", str(out), "--trials", "0"]) == 2
    assert "--trials: expected an integer from 1 to 100000, got 0" in capsys.readouterr().err
