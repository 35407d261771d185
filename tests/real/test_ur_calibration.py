"""UR controller calibration import (optcal.data.ur_calibration, ``optcal ur-import``).

- bad input: one-line DataError naming the file and the line/field, CLI exit 2, nothing written;
- exactness of the Hayati re-parametrisation (flange pose raw vs written file loaded back,
  1000 random joint vectors) on synthetic deltas (always) and on the three real factory
  calibrations applied to the UR10 and UR10e nominals;
- conditioning (largest |length| of raw vs written), the identifiable combinations and the
  exact invariants of the parallel group 2-3-4, mm/deg conversion.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

from optcal.cli import main
from optcal.cli.ur_import import nominal_combinations
from optcal.data.ur_calibration import apply_ur_calibration, well_conditioned
from optcal.data.ur_calibration_file import parse_ur_calibration, read_ur_calibration
from optcal.data.ur_invariants import flange_difference, group_invariants, identifiable_combinations, parallel_groups
from optcal.errors import DataError
from optcal.model import Joint, dump_robot, load_robot, parse_robot

from ..conftest import REPO

UR10E = REPO / "yaml_robots" / "ur10e.yaml"
UR10 = REPO / "yaml_robots" / "ur10.yaml"
FACTORY = REPO / "problems" / "data" / "real" / "ur_factory_deltas"
POS_TOL_M = 1e-12          # 1e-9 mm
ROT_TOL = 1e-12


def conf_text(theta, a, d, alpha, status=2):
    def fmt(v):
        return "[ " + ", ".join(repr(float(x)) for x in v) + "]"
    return (f"[mounting]\ndelta_theta = {fmt(theta)}\ndelta_a = {fmt(a)}\ndelta_d = {fmt(d)}\n"
            f"delta_alpha = {fmt(alpha)}\ncalibration_status = {status} # 2 == Linearised\n")


def synthetic_conf(seed=0):
    """Deltas of an arm whose axes 2-4 are slightly skew (d2, d3 of metres, opposite signs)."""
    rng = np.random.default_rng(seed)
    theta = rng.normal(0, 1e-3, 6)
    a = rng.normal(0, 1e-4, 6)
    d = rng.normal(0, 1e-4, 6)
    alpha = rng.normal(0, 2e-3, 6)
    d[1], d[2] = 2.5, -2.5 + 1e-4      # far common normals, as on real UR controllers
    return conf_text(theta, a, d, alpha)


def written_model(raw, nominal):
    """The well-conditioned model exactly as its robot file loads back."""
    return parse_robot(yaml.safe_load(dump_robot(well_conditioned(raw, nominal))), "<written>")


# ---------------------------------------------------------------- bad input
BAD = [
    ("[mounting]\ndelta_theta = [0, 0, 0, 0, 0, 0]\ndelta_a = [0, 0, 0,",
     "UR calibration file '{p}', line 3, field 'delta_a': list is not closed with ']' (truncated file?)"),
    ("[mounting]\ndelta_theta = [0, 0, x, 0, 0, 0]\n",
     "UR calibration file '{p}', line 2, field 'delta_theta[3]': expected a finite number, got 'x'"),
    ("[mounting]\ndelta_theta = [0, 0, nan, 0, 0, 0]\n",
     "UR calibration file '{p}', line 2, field 'delta_theta[3]': expected a finite number, got 'nan'"),
    ("[other]\nx = 1\n", "UR calibration file '{p}': missing section [mounting]"),
    ("", "UR calibration file '{p}': missing section [mounting]"),
    ("[mounting]\ndelta_theta = [0, 0, 0, 0, 0, 0]\ndelta_a = [0, 0, 0, 0, 0, 0]\ndelta_d = [0, 0, 0, 0, 0, 0]\n",
     "UR calibration file '{p}', field 'delta_alpha': missing in section [mounting]"),
    ("[mounting]\ndelta_theta = [0, 0, 0, 0, 0, 0]\ndelta_a = [0, 0, 0, 0, 0]\ndelta_d = [0, 0, 0, 0, 0, 0]\n"
     "delta_alpha = [0, 0, 0, 0, 0, 0]\n",
     "UR calibration file '{p}', line 3, field 'delta_a': 5 values, but delta_theta has 6 (one per joint)"),
    ("[mounting]\ndelta_theta = [0, 0, 0, 0, 0, 0]\ndelta_theta = [0, 0, 0, 0, 0, 0]\n",
     "UR calibration file '{p}', line 3, field 'delta_theta': duplicated key (first on line 2)"),
    ("[mounting]\ndelta_theta 0 0 0\n",
     "UR calibration file '{p}', line 2: malformed line 'delta_theta 0 0 0' (expected 'key = value')"),
    ("[mounting]\ndelta_theta = 0.1\n",
     "UR calibration file '{p}', line 2, field 'delta_theta': expected a list '[v1, v2, ...]', got '0.1'"),
    ("[mounting]\ndelta_theta = [0, 0, 2e4, 0, 0, 0]\n",
     "UR calibration file '{p}', line 2, field 'delta_theta[3]': |20000| is larger than 10000; check the units"),
    ("[mounting]\ncalibration_status = 2.0\n",
     "UR calibration file '{p}', line 2, field 'calibration_status': expected an integer, got '2.0'"),
]


@pytest.mark.parametrize("text, message", BAD)
def test_bad_calibration_file_message(tmp_path, text, message):
    path = tmp_path / "calibration.conf"
    path.write_text(text)
    with pytest.raises(DataError) as exc:
        read_ur_calibration(path)
    assert str(exc.value) == message.format(p=path)


def test_missing_file_and_joint_count(tmp_path):
    with pytest.raises(DataError, match="UR calibration file '.*nope.conf': file not found"):
        read_ur_calibration(tmp_path / "nope.conf")
    path = tmp_path / "c.conf"
    path.write_text(conf_text([0] * 7, [0] * 7, [0] * 7, [0] * 7))
    with pytest.raises(DataError) as exc:
        apply_ur_calibration(load_robot(UR10E), read_ur_calibration(path))
    assert str(exc.value) == (f"UR calibration file '{path}', line 2, field 'delta_theta': 7 values, but "
                              f"nominal robot file '{UR10E}' has 6 joints")


def test_mdh_nominal_is_rejected(tmp_path):
    nominal = load_robot(UR10E).replace(convention="mdh")
    cal = parse_ur_calibration(synthetic_conf(), "c.conf")
    with pytest.raises(DataError, match="UR deltas are standard DH corrections"):
        apply_ur_calibration(nominal, cal)


@pytest.mark.parametrize("text", [BAD[0][0], BAD[6][0]])
def test_cli_bad_input_exit_2_nothing_written(tmp_path, capsys, text):
    conf = tmp_path / "c.conf"
    conf.write_text(text)
    out = tmp_path / "out.yaml"
    assert main(["ur-import", str(conf), "--nominal", str(UR10E), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"optcal: error: UR calibration file '{conf}', line ")
    assert not out.exists()


def test_status_not_linearised_warns():
    with pytest.warns(UserWarning, match="calibration_status'.*2 = linearised"):
        parse_ur_calibration(conf_text([0] * 6, [0] * 6, [0] * 6, [0] * 6, status=1), "c.conf")


# ---------------------------------------------------------------- exactness, synthetic
@pytest.mark.parametrize("seed", [0, 1])
def test_synthetic_deltas_exact_and_bounded(seed):
    nominal = load_robot(UR10E)
    raw = apply_ur_calibration(nominal, parse_ur_calibration(synthetic_conf(seed), "c.conf"))
    new = written_model(raw, nominal)
    dpos, drot = flange_difference(raw, new, 1000, seed=seed)
    assert dpos < POS_TOL_M and drot < ROT_TOL
    assert [j.beta is not None for j in new.joints] == [False, True, True, False, False, False]
    assert new.joints[1].d == 0.0 and new.joints[2].d == 0.0
    assert max(abs(v) for j in new.joints for v in (j.d, j.a)) < 0.7
    for jn, jw in zip(nominal.joints, new.joints):
        assert abs(jw.theta - jn.theta) < 0.01 and abs(jw.alpha - jn.alpha) < 0.01


def test_mm_deg_nominal_gets_converted_deltas():
    nom_m = load_robot(UR10E)
    nom_mm = nom_m.replace(length_unit="mm", angle_unit="deg", joints=tuple(
        Joint(j.type, j.d * 1000, j.theta, j.a * 1000, j.alpha, j.beta, j.limits) for j in nom_m.joints))
    cal = parse_ur_calibration(synthetic_conf(3), "c.conf")
    raw_m, raw_mm = apply_ur_calibration(nom_m, cal), apply_ur_calibration(nom_mm, cal)
    new_m, new_mm = written_model(raw_m, nom_m), written_model(raw_mm, nom_mm)
    dpos, drot = flange_difference(raw_mm, new_mm, 1000)
    assert dpos < 1e-9 and drot < ROT_TOL              # 1e-9 mm
    for jm, jmm in zip(new_m.joints, new_mm.joints):
        assert jmm.d == pytest.approx(jm.d * 1000, abs=1e-9)
        assert jmm.a == pytest.approx(jm.a * 1000, abs=1e-9)
        assert jmm.alpha == pytest.approx(jm.alpha, abs=1e-12)


def test_combinations_of_parallel_group():
    nominal = load_robot(UR10E)
    assert parallel_groups(nominal) == [[1, 2]]
    raw = apply_ur_calibration(nominal, parse_ur_calibration(synthetic_conf(), "c.conf"))
    new = written_model(raw, nominal)
    combos = identifiable_combinations(nominal, raw, new, nominal_combinations(nominal))
    assert set(combos["linear"]) == {"d4"}
    assert combos["linear"]["d4"]["terms"] == {"d4": 1.0, "d2": 1.0, "d3": 1.0}
    expected = sum(raw.joints[i].d - nominal.joints[i].d for i in (1, 2, 3))
    assert combos["linear"]["d4"]["raw"] == pytest.approx(expected, abs=1e-15)
    (group,) = combos["groups"]
    assert group["joints"] == [2, 3, 4]
    # exact invariants: frames 1 and 4 are the controller's in both models
    for a, b in zip(group_invariants(raw, [1, 2]), group_invariants(new, [1, 2])):
        assert a == pytest.approx(b, abs=1e-12)
    # to first order the exact twist is the sum of the theta deltas
    assert group["twist"]["raw"] == pytest.approx(group["sum_theta"]["raw"], abs=1e-4)


# ---------------------------------------------------------------- real factory calibrations
@pytest.fixture(scope="module")
def factory():
    return FACTORY


@pytest.mark.parametrize("nominal_path", [UR10, UR10E], ids=["ur10", "ur10e"])
@pytest.mark.parametrize("robot", ["A", "B", "C"])
def test_real_factory_calibration_exact(factory, nominal_path, robot):
    nominal = load_robot(nominal_path)
    raw = apply_ur_calibration(nominal, read_ur_calibration(factory / f"robot_{robot}.conf"))
    new = written_model(raw, nominal)
    dpos, drot = flange_difference(raw, new, 1000, seed=7)
    assert dpos < POS_TOL_M, dpos
    assert drot < ROT_TOL, drot
    raw_len = max(abs(v) for j in raw.joints for v in (j.d, j.a))
    new_len = max(abs(v) for j in new.joints for v in (j.d, j.a))
    assert raw_len > 1.0                      # metres of common-normal offsets ...
    assert new_len < 0.62                     # ... become the arm's own link lengths
    assert all(abs(j.theta) < 0.01 for j in new.joints)


def test_cli_real_json(factory, tmp_path, capsys):
    out = tmp_path / "B.yaml"
    assert main(["ur-import", str(factory / "robot_B.conf"), "--nominal", str(UR10E), "-o", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["max_position_diff"] < POS_TOL_M and report["max_rotation_diff"] < ROT_TOL
    assert report["n_samples"] == 1000
    assert report["largest_parameter"]["raw"]["length"] == {"name": "d3", "value": -309.88394307789747}
    assert abs(report["largest_parameter"]["written"]["length"]["value"]) < 0.62
    # published deltas: dd2 + dd3 + dd4 = 303.469... - 309.884... + 6.415... m
    assert report["combinations"]["linear"]["d4"]["raw"] == pytest.approx(-2.0836776e-4, abs=1e-9)
    assert report["combinations"]["groups"][0]["sum_theta"]["raw"] == pytest.approx(-3.7123e-6, abs=1e-9)
    loaded = load_robot(out)
    raw = apply_ur_calibration(load_robot(UR10E), read_ur_calibration(factory / "robot_B.conf"))
    assert flange_difference(raw, loaded, 1000, seed=3)[0] < POS_TOL_M
    assert math.isclose(loaded.joints[1].d, 0.0) and loaded.joints[1].beta is not None
