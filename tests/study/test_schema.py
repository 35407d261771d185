"""Problem-file schema: every shipped file loads; bad files give one-line messages naming the
file and the field."""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from optcal.errors import ProblemError
from optcal.study.schema import load_problem, parse_problem

from ..conftest import REPO

PAPER_ROBOT = str(REPO / "yaml_robots" / "zhang2022_6r.yaml")
PROBLEMS = sorted((REPO / "problems").glob("*.yaml"))


def small_problem(**overrides) -> dict:
    """A small, fast simulation study of the paper robot (a document, override any key)."""
    doc = {
        "name": "small",
        "robot": PAPER_ROBOT,
        "measure": "position",
        "true_errors": {"values": {"d1": 0.5, "d2": 0.15, "d3": 0.47, "theta2": 0.12, "theta5": 0.04,
                                   "a5": 0.54, "alpha5": 0.11, "d5": 0.24}},
        "calibration": {"count": 20, "seed": 1},
        "validation": {"count": 10, "seed": 2},
        "noise": {"joint": {"distribution": "uniform", "half_width": 0.0001, "unit": "rad"},
                  "measurement": {"distribution": "uniform", "half_width": 0.3, "unit": "mm"}},
        "grid": [{"formulation": "reduced", "solver": "gauss-newton"}],
        "iterations": 5,
        "tolerance": 1e-9,
        "backend": "numpy",
        "trials": 3,
        "seed": 7,
    }
    doc.update(overrides)
    return doc


def write_problem(tmp_path, name="p.yaml", **overrides):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(small_problem(**overrides), sort_keys=False), encoding="utf-8")
    return path


SIMULATION_PROBLEMS = [p for p in PROBLEMS if yaml.safe_load(p.read_text()).get("kind") is None]  # other kinds: own schema


@pytest.mark.parametrize("path", SIMULATION_PROBLEMS, ids=lambda p: p.name)
def test_shipped_problem_files_load(path):
    spec = load_problem(path)
    assert spec.grid and spec.trials >= 1


def test_units_are_converted_to_internal():
    spec = load_problem(REPO / "problems" / "zhang2022_noise.yaml")
    layout = spec.layout
    dp = np.asarray(spec.true_errors.values)
    assert dp[layout.index("theta3")] == pytest.approx(0.11 * math.pi / 180)
    assert dp[layout.index("d4")] == pytest.approx(1.10)
    assert spec.noise.joint.spread == pytest.approx((1e-4,) * 6)
    assert spec.noise.position.spread == pytest.approx((0.3,) * 3)
    assert spec.calibration.count == 60 and spec.validation.count == 60


def test_meter_robot_gets_mm_noise_in_meters(tmp_path):
    doc = small_problem(robot=str(REPO / "yaml_robots" / "ur5.yaml"), true_errors=None,
                        noise={"measurement": {"distribution": "normal", "sigma": [0.1, 0.2, 0.3], "unit": "mm"}})
    spec = parse_problem(doc, tmp_path / "x.yaml")
    assert spec.noise.position.spread == pytest.approx((1e-4, 2e-4, 3e-4))


def test_grid_expands_solvers_and_lambdas(tmp_path):
    doc = small_problem(grid=[{"formulation": "regularized", "lambda": [0.0, 1e-3], "solver": "gauss-newton"},
                              {"formulation": "reduced", "solver": ["gauss-newton", "levenberg-marquardt"]}])
    spec = parse_problem(doc, tmp_path / "x.yaml")
    assert [e.label for e in spec.grid] == ["regularized(lambda=0)/gauss-newton",
                                            "regularized(lambda=0.001)/gauss-newton",
                                            "reduced/gauss-newton", "reduced/levenberg-marquardt"]


def test_random_true_errors_per_kind(tmp_path):
    doc = small_problem(true_errors={"random": {"length": {"distribution": "uniform", "half_width": 0.5},
                                                "theta": {"distribution": "normal", "sigma": 0.1}}})
    spec = parse_problem(doc, tmp_path / "x.yaml")
    dp = spec.true_errors.draw(np.random.default_rng(0))
    layout = spec.layout
    assert np.all(np.abs(dp[[layout.index(n) for n in ("d1", "a3")]]) <= 0.5)
    assert dp[layout.index("alpha2")] == 0.0  # no distribution for alpha: exact
    assert dp[layout.index("theta2")] != 0.0


BAD = [
    ({"trials": 0}, "field 'trials': expected an integer from 1 to 100000, got 0"),
    # the checkers of optcal.checks, one case each (issue 13)
    ({"description": 5}, "field 'description': expected a non-empty string, got 5"),
    ({"reference": [1, 2]}, "field 'reference': expected a mapping of name: number, got [1, 2]"),
    ({"reference": {"paper": "x"}}, "field 'reference.paper': expected a finite number, got 'x'"),
    ({"keep": "d1"}, "field 'keep': expected a non-empty list of parameter names, got 'd1'"),
    ({"keep": ["d1", "q9"]}, "field 'keep[1]': unknown parameter 'q9' (known: d1,"),
    ({"grid": []}, "field 'grid': expected a non-empty list of {formulation, solver} entries, got []"),
    ({"grid": [{"formulation": "full", "solver": []}]}, "field 'grid[1].solver': expected a non-empty list of solver names, got []"),
    ({"sweep": {"noise_scale": []}}, "field 'sweep.noise_scale': expected a non-empty list of values, got []"),
    ({"params": 3}, "field 'params': expected a name list (all, offsets, frames or NAME,...), got 3"),
    ({"calibration": {"count": 20, "margin": 0.6}}, "field 'calibration.margin': expected a number in [0, 0.49], got 0.6"),
    ({"trials": "many"}, "field 'trials': expected an integer, got 'many'"),
    ({"measure": "orientation"}, "field 'measure': expected one of position, pose, got 'orientation'"),
    ({"colour": "red"}, "field 'colour': unknown key"),
    ({"robot": "missing.yaml"}, "field 'robot': file not found: 'missing.yaml'"),
    ({"true_errors": {"values": {"d7": 1.0}}}, "field 'true_errors.values.d7': unknown key"),
    ({"true_errors": {"values": {"d1": "big"}}}, "field 'true_errors.values.d1': expected a finite number, got 'big'"),
    ({"true_errors": {"values": {"d1": float("nan")}}}, "field 'true_errors.values.d1': expected a finite number"),
    ({"noise": {"joint": {"distribution": "uniform", "half_width": -1, "unit": "rad"}}},
     "field 'noise.joint.half_width': expected a number >= 0, got -1"),
    ({"noise": {"joint": {"distribution": "uniform", "half_width": 1e-4, "unit": "furlong"}}},
     "field 'noise.joint.unit': expected one of rad, deg, got 'furlong'"),
    ({"noise": {"measurement": {"distribution": "uniform", "half_width": 0.3}}},
     "field 'noise.measurement.unit': missing (mm or m)"),
    ({"noise": {"measurement": {"distribution": "cauchy", "sigma": 0.3, "unit": "mm"}}},
     "field 'noise.measurement.distribution': expected one of uniform, normal, gaussian, got 'cauchy'"),
    ({"noise": {"measurement": {"distribution": "uniform", "half_width": [0.3, 0.3], "unit": "mm"}}},
     "field 'noise.measurement.half_width': expected a list of 3 numbers (or one number for all), got [0.3, 0.3]"),
    ({"noise": {"rotation": {"distribution": "normal", "sigma": 0.01, "unit": "deg"}}},
     "field 'noise.rotation': rotation noise needs 'measure: pose'"),
    ({"grid": []}, "field 'grid': expected a non-empty list"),
    ({"grid": [{"formulation": "reduced"}]}, "field 'grid[1].solver': missing"),
    ({"grid": [{"formulation": "reduce", "solver": "gauss-newton"}]},
     "field 'grid[1].formulation': expected one of full, reduced, constrained, regularized, bounded, got 'reduce'"),
    ({"grid": [{"formulation": "reduced", "solver": "newton"}]}, "field 'grid[1].solver': expected one of"),
    ({"grid": [{"formulation": "regularized", "solver": "gauss-newton"}]}, "field 'grid[1].lambda': missing"),
    ({"grid": [{"formulation": "reduced", "solver": "gauss-newton", "lambda": 1.0}]},
     "field 'grid[1].lambda': only the regularized and bounded formulations take a lambda"),
    ({"grid": [{"formulation": "bounded", "solver": "ipopt", "bounds": {"d9": 1.0}}]},
     "field 'grid[1].bounds.d9': unknown key"),
    ({"grid": [{"formulation": "reduced", "solver": "gauss-newton"}] * 2}, "duplicate grid entry 'reduced/gauss-newton'"),
    ({"calibration": {"count": 20, "sampler": "sobol"}},
     "field 'calibration.sampler': expected one of uniform, csv, design, got 'sobol'"),
    ({"calibration": {"sampler": "csv"}}, "field 'calibration.file': missing"),
    ({"calibration": {"sampler": "design"}}, "field 'calibration.index': missing"),
    ({"validation": {"count": -3}}, "field 'validation.count': expected an integer from 1 to 20000, got -3"),
    ({"sweep": {"noise_scale": []}}, "field 'sweep.noise_scale': expected a non-empty list"),
    ({"sweep": {"temperature": [1, 2]}}, "field 'sweep.temperature': unknown key"),
    ({"kind": "real"}, "field 'kind': expected simulation here"),
]


@pytest.mark.parametrize("override,message", BAD, ids=[m for _, m in BAD])
def test_bad_problem_files(tmp_path, override, message):
    path = write_problem(tmp_path, **override)
    with pytest.raises(ProblemError) as exc:
        load_problem(path)
    text = str(exc.value)
    assert "\n" not in text
    assert text.startswith(f"problem file '{path}'")
    assert message in text


def test_duplicate_keys_and_malformed_yaml(tmp_path):
    p = tmp_path / "dup.yaml"
    p.write_text(f"robot: {PAPER_ROBOT}\ntrials: 2\ntrials: 3\ngrid: []\n", encoding="utf-8")
    with pytest.raises(ProblemError, match=r"problem file '.*dup.yaml', line 3: malformed YAML \(duplicated key 'trials'\)"):
        load_problem(p)
    q = tmp_path / "code.yaml"
    q.write_text("robot: !!python/object/apply:os.system ['echo hi']\n", encoding="utf-8")
    with pytest.raises(ProblemError, match="malformed YAML"):
        load_problem(q)


def test_missing_required_keys(tmp_path):
    doc = small_problem()
    del doc["grid"]
    with pytest.raises(ProblemError, match=r"field 'grid': missing$"):
        parse_problem(doc, tmp_path / "x.yaml")
    with pytest.raises(ProblemError, match="expected a mapping at the top level"):
        parse_problem([1, 2], tmp_path / "x.yaml")


def test_pose_file_errors_name_row_and_column(tmp_path):
    csv = tmp_path / "poses.csv"
    csv.write_text("q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0\n0,0,99,0,0,0\n", encoding="utf-8")
    path = write_problem(tmp_path, calibration={"sampler": "csv", "file": "poses.csv"})
    with pytest.raises(ProblemError, match=r"pose file '.*poses.csv', row 2, column 'q3': joint 3 value 99 deg is outside"):
        load_problem(path)
    rows = "".join(f"{k},{10 * k},{5 * k},0,0,0\n" for k in range(2, 8))  # 8 poses: enough equations
    csv.write_text("q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0\n0,10,20,0,0,0\n" + rows, encoding="utf-8")
    spec = load_problem(path)
    assert spec.calibration.count == 8
    assert spec.calibration.poses[1][2] == pytest.approx(20 * math.pi / 180)


def test_params_and_fix_calibrate_a_subset_on_full_truth(tmp_path):
    """Problem files take ``params`` / ``fix`` (issue 11 item 4): the true errors stay on every
    parameter, only the selection is identified, the fixed ones are reported as 0."""
    from optcal.study.runner import run_trial

    spec = parse_problem(small_problem(params="offsets,d1", fix=["theta6"]), tmp_path / "x.yaml")
    assert spec.layout.n == 24
    assert spec.calibration_layout.names == ("d1", "theta1", "theta2", "theta3", "theta4", "theta5")
    rec = run_trial(spec, 0, 0)
    entry = rec["entries"][0]
    assert entry["status"] == "converged", entry
    dp = dict(zip(spec.layout.names, entry["dp"]))
    assert all(dp[n] == 0.0 for n in spec.layout.names if n not in spec.calibration_layout.names)
    assert abs(dp["d1"] - 0.5) < 0.5 and dp["theta1"] != 0.0
    assert len(rec["true_errors"]) == 24
    with pytest.raises(ProblemError, match=r"field 'fix': unknown parameter 'theta9'"):
        parse_problem(small_problem(fix="theta9"), tmp_path / "x.yaml")


def test_bounds_leave_the_frames_free_unless_named(tmp_path):
    """Issue 11 item 2: one bound, and the length / angle groups, act on the joint parameters;
    a frame parameter is bounded only when named."""
    def bounds(value):
        doc = small_problem(base=True, tool=True,
                            grid=[{"formulation": "bounded", "solver": "ipopt", "bounds": value}])
        return dict(parse_problem(doc, tmp_path / "x.yaml").grid[0].bounds)

    one = bounds(0.5)
    assert one["d1"] == 0.5 and not any(n.startswith(("base_", "tool_")) for n in one)
    groups = bounds({"length": 0.5, "angle": 0.1, "base_x": 3.0})
    assert groups["a2"] == 0.5 and groups["alpha2"] == 0.1 and groups["base_x"] == 3.0
    assert "base_y" not in groups and "tool_yaw" not in groups


REGULARIZED = {"formulation": "regularized", "solver": "gauss-newton", "lambda": 1e-3}
REDUCED = {"formulation": "reduced", "solver": "gauss-newton"}


@pytest.mark.parametrize("count,grid", [(7, [REDUCED]), (1, [REGULARIZED])], ids=["reduced", "regularized"])
def test_pose_count_is_checked_against_what_the_formulation_estimates(tmp_path, count, grid):
    """As identify (issue 22 item 5): 7 poses x 3 = 21 equations are enough for the 19 combinations
    of the paper robot's 24 parameters; regularized needs one equation (no free frames)."""
    spec = parse_problem(small_problem(calibration={"count": count, "seed": 1}, grid=grid), tmp_path / "p.yaml")
    assert spec.calibration.count == count


def test_too_few_poses_names_the_formulation_that_needs_more(tmp_path):
    doc = small_problem(calibration={"count": 6, "seed": 1}, grid=[REGULARIZED, REDUCED])
    with pytest.raises(ProblemError, match=r"field 'calibration.count': 6 poses x 3 position rows = 18 equations "
                                           r"< 19 identifiable combinations \(of 24 parameters\) of the reduced "
                                           r"formulation \(use at least 7 poses\)$"):
        parse_problem(doc, tmp_path / "p.yaml")
    doc = small_problem(params="d1,d2,d3,theta2", calibration={"count": 2, "seed": 1})  # 4 parameters, 6 equations
    assert parse_problem(doc, tmp_path / "p.yaml").calibration.count == 2
