"""Display units (issue 22 item 11): lengths in mm / um and angles in deg / mdeg chosen from a
column's magnitudes, positional numbers (no e-notation) in every console line and report table,
files and JSON in the robot's units; "before calibration" with the frames registered."""
from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from optcal.cli import main
from optcal.report.units import angle_unit, length_unit, plain, shown, stats_text, units_by_kind

from ..conftest import REPO, ROBOTS
from ..study.test_schema import write_problem

E_NOTATION = re.compile(r"\d[eE][+-]?\d")


@pytest.mark.parametrize("values, unit, name, text", [
    ([0.000399152], "m", "mm", "0.3992"),
    ([2.4e-05], "m", "um", "24.00"),
    ([3.197], "m", "mm", "3197"),
    ([0.0, 0.0], "m", "mm", "0"),
    ([0.5], "mm", "mm", "0.5000"),
    ([0.00002], "mm", "um", "0.02000"),
])
def test_length_unit_from_the_column_magnitudes(values, unit, name, text):
    u = length_unit(values, unit)
    assert u.name == name and u.text(values[0]) == text and not E_NOTATION.search(u.text(values[0]))


def test_angle_unit_and_plain_numbers():
    assert angle_unit([2.4e-5]).name == "mdeg" and angle_unit([2.4e-5]).text(2.4e-5) == "1.375"
    assert angle_unit([0.01]).name == "deg" and angle_unit([0.5], "deg").name == "deg"
    assert angle_unit([0.0005], "deg").name == "mdeg"
    assert shown(0.000399152, "m") == "0.3992 mm" and shown(0.1, "rad") == "5.730 deg"
    for v in (1e-9, 1.234e-12, -7.5e-6, 123456789.0):
        assert not E_NOTATION.search(plain(v)) and float(plain(v)) == pytest.approx(v, rel=1e-3)
    assert plain(None) == "-" and plain(float("nan")) == "-" and plain(float("inf")) == "inf"
    assert plain(0.00012346, sign=True) == "+0.0001235"
    assert stats_text({"rms": 1.5e-5, "max": 3e-5}, "m") == ("um", "rms 15.00, max 30.00")
    mixed = units_by_kind([0.002, 0.001, 1e-5, 2e-5], ["m", "m", "rad", "rad"])
    assert (mixed["m"].name, mixed["rad"].name) == ("mm", "mdeg")


@pytest.fixture(scope="module")
def ur_identify(tmp_path_factory):
    """identify on the shipped UR10 camera data (metres, radians), table and JSON."""
    d = tmp_path_factory.mktemp("units")
    data = REPO / "problems" / "data" / "real" / "ur10_camera" / "calibration.csv"
    mapping = d / "map.yaml"
    import yaml

    doc = yaml.safe_load((REPO / "problems" / "ur10e_camera_urdf.yaml").read_text())
    mapping.write_text(yaml.safe_dump({"mapping": doc["mapping"]}))
    argv = ["identify", str(ROBOTS / "ur10e.yaml"), str(data), "--mapping", str(mapping), "--base", "--tool",
            "--measure", "pose", "-o"]
    return argv, d


def test_identify_table_of_a_metre_robot_shows_mm_and_deg(ur_identify, capsys):
    argv, d = ur_identify
    assert main(argv + [str(d / "cal.yaml")]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line.startswith(("d2 ", "base_z", "alpha3"))}
    assert rows["base_z"][2] == "mm" and rows["alpha3"][2] in ("deg", "mdeg")
    assert "residual position error (mm)" in out and "residual rotation error (deg)" in out
    assert not E_NOTATION.search(out.split("parameter", 1)[1]), out
    assert main(argv + [str(d / "cal2.yaml"), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    table_mm = float(rows["base_z"][1])
    assert doc["parameters"]["base_z"] == pytest.approx(table_mm / 1000, rel=1e-3)   # JSON stays in metres


def test_info_of_a_metre_robot_shows_mm_and_deg(capsys):
    assert main(["info", str(ROBOTS / "ur10e.yaml")]) == 0
    out = capsys.readouterr().out
    assert "d (mm)" in out and "alpha (deg)" in out and "-612.700" in out and "90.0000" in out
    assert "xyz = [-1184.25" in out and "] mm" in out and not E_NOTATION.search(out)


def test_before_calibration_registers_a_far_measurement_frame(tmp_path):
    """A tracker 3 m away (true base_x = 3 m) is not a 3 m error before calibration."""
    problem = write_problem(tmp_path, robot=str(ROBOTS / "ur5.yaml"), base=True, trials=1,
                            true_errors={"values": {"base_x": 3.0, "base_yaw": 0.5, "d2": 0.0005, "a3": 0.0004}},
                            noise={"measurement": {"distribution": "normal", "sigma": 0.01, "unit": "mm"}},
                            grid=[{"formulation": "reduced", "solver": "gauss-newton"}])
    out = tmp_path / "out"
    assert main(["run", str(problem), "-o", str(out), "--workers", "1", "--json"]) == 0
    res = json.loads((out / "results.json").read_text())
    before = res["entries"][0]["before"]["mean"]
    assert before < 0.01, before                 # metres: a few mm of joint errors, not 3 m
    assert before > res["entries"][0]["after"]["mean"]
    text = (out / "report.md").read_text()
    assert "registered in closed form" in text and f"robot: ur5 (`{ROBOTS / 'ur5.yaml'}`)" in text


def test_ur_import_and_analyze_lines_in_display_units(tmp_path, capsys):
    conf = REPO / "problems" / "data" / "real" / "ur_factory_deltas" / "robot_A.conf"
    assert main(["ur-import", str(conf), "--nominal", str(ROBOTS / "ur10e.yaml"), "-o", str(tmp_path / "a.yaml")]) == 0
    out = capsys.readouterr().out
    assert "a (mm)" in out and "-612.915" in out and "below 0.001 um" in out and not E_NOTATION.search(out)
    assert main(["analyze", str(ROBOTS / "ur10e.yaml"), "--tool"]) == 0
    out = capsys.readouterr().out
    # a5~ = a5 - 0.11655 m/rad theta5 in mm/deg: 0.11655 * 1000 * pi / 180
    coef = float(re.search(r"a5~ = a5 - ([0-9.]+) theta5", out).group(1))
    assert coef == pytest.approx(0.11655e3 * math.pi / 180, rel=1e-5)


# ---- issue 22 item 14: the contract the messages cite ships as docs/spec.md ----

def test_messages_cite_docs_spec_md_and_it_lists_every_command():
    from optcal.cli import COMMANDS

    bare = re.compile(r"(?<!docs/spec\.md )\bSPEC\b(?!_)")
    offenders = [f"{p.relative_to(REPO)}:{k}" for p in (REPO / "optcal").rglob("*.py")
                 for k, line in enumerate(p.read_text(encoding="utf-8").splitlines(), start=1) if bare.search(line)]
    assert not offenders, offenders
    spec = (REPO / "docs" / "spec.md").read_text(encoding="utf-8")
    assert all(f"optcal {name} " in spec for name in COMMANDS), [n for n in COMMANDS if f"optcal {n} " not in spec]
    assert "## 3. Measurement file" in spec and "(docs/spec.md)" in (REPO / "README.md").read_text(encoding="utf-8")


# ---- issue 22 item 15: messages that say what is wrong ----

def _error(capsys, argv):
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    return err


def test_swapped_arguments_semicolon_csv_and_renamed_columns(tmp_path, capsys):
    robot, data = ROBOTS / "ur10e.yaml", REPO / "problems" / "data" / "real" / "ur10_camera" / "calibration.csv"
    out = tmp_path / "cal.yaml"
    assert "arguments swapped" in _error(capsys, ["identify", data, robot, "-o", out])
    assert "arguments swapped" in _error(capsys, ["identify", robot, robot, "-o", out])
    renamed = tmp_path / "meas.txt"      # a CSV without a .csv name, given as the robot with --chain
    renamed.write_text(data.read_text())
    assert "arguments swapped" in _error(capsys, ["identify", renamed, "--chain", "a:b", robot, "-o", out])
    semi = tmp_path / "semi.csv"
    semi.write_text("q1;q2;q3;q4;q5;q6;x;y;z\n" + ";".join(["0.1"] * 9) + "\n")
    err = _error(capsys, ["identify", robot, semi, "-o", out])
    assert "semicolon-separated" in err and "','" in err and "1 columns" not in err
    err = _error(capsys, ["identify", robot, data, "-o", out])
    assert "--mapping" in err and "shoulder_pan_joint" in err
    assert not out.exists()


# ---- issue 22 item 15: figures ----

from .test_report import study  # noqa: E402,F401  (the shared small study, module scope)


def test_figures_with_long_labels_and_readable_reference_labels(study):  # noqa: F811
    import dataclasses

    from optcal.report.figures import (plot_iterations, plot_lambda_path, plot_per_sample,
                                       plot_singular_values, plot_spatial)
    from optcal.report.reference import readable

    from ..cli.test_run_report import PNG_MAGIC

    results, _, _ = study
    long = "regularized(lambda=0.01, prior from the stated tolerances of the set-up)/levenberg-marquardt"
    entries = tuple(dataclasses.replace(e, label=f"{long} #{k}") for k, e in enumerate(results.entries))
    d = results.cases[0].trial0
    detail = dataclasses.replace(d, after_vectors={f"{long} #{k}": v for k, v in enumerate(d.after_vectors.values())})
    cases = (dataclasses.replace(results.cases[0], trial0=detail),) + tuple(results.cases[1:])
    renamed = dataclasses.replace(results, entries=entries, cases=cases)
    for plot in (plot_spatial, plot_iterations, plot_lambda_path, plot_per_sample, plot_singular_values):
        assert plot(renamed)[:8] == PNG_MAGIC, plot.__name__
    assert readable("paper_mean_error_before_mm") == "paper: mean error before"
    assert readable("peer_joint_offset_loo") == "peer: joint offset LOO"
    text = (study[2] / "report.md").read_text()
    assert "error vectors" not in text and "position error magnitude" in text.lower()


def test_round_off_reads_as_zero_not_as_twelve_decimals():
    u = length_unit([1e-6, 2e-6], "m")
    assert u.name == "um" and u.text(3.4e-19) == "~0" and u.text(0.0) == "0" and u.text(1e-6) == "1.000"


@pytest.mark.parametrize("robot_unit,lengths,name", [("m", [0.0004, 0.0002], "um"), ("m", [0.002], "mm"),
                                                     ("mm", [0.9, 0.5], "um"), ("mm", [], "mm")])
def test_accuracy_and_calibration_units_are_the_shared_ones(robot_unit, lengths, name):
    """The accuracy tables and the calibration reports choose units through optcal.report.units:
    mm from a largest length of 1 mm, deg (accuracy) from 1 deg, deg (calibration) from 0.1 deg."""
    from optcal.accuracy import display
    from optcal.report import units
    from optcal.report.calibration import DisplayUnits

    acc = display.length_unit(lengths, robot_unit)
    shared = units.length_unit(lengths, robot_unit, by="max", table=units.WHOLE_MM)
    assert isinstance(acc, units.DisplayUnit) and (acc.name, acc.factor) == (shared.name, shared.factor) == (
        name, units.METRES[robot_unit] / units.METRES[name])
    cal = DisplayUnits.for_unit(robot_unit, lengths, [np.radians(0.5)])
    assert (cal.length_unit, cal.length, cal.angle_unit) == (name, shared.factor, "deg")
    assert display.angle_unit([np.radians(0.5)]).name == "mdeg"
