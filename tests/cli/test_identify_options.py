"""identify's held-out check and the options of issue 22 items 9 and 10: ``--cv``, ``--lambda
evidence`` (the default of regularized), ``--lambda cv``, ``--prior``, ``--bound-length`` / ``--bound-angle``, ``--limit-margin``."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest

from optcal.cli import main
from optcal.model import load_robot
from optcal.problem.lambda_choice import CV_GRID, CV_RULE, FRAMES_Z, ONE_SE
from optcal.problem.lambda_evidence import EVIDENCE_RULE

from ..conftest import SHARED_REAL
from .test_identify_checks import FANUC, simulate, write

TIAGO = SHARED_REAL / "tiago_mocap"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def fanuc_csv(tmp_path_factory):
    return write(tmp_path_factory.mktemp("opts"), "fanuc.csv", simulate(m=24, seed=4)[0])


def test_cv_reports_the_held_out_error(capsys, tmp_path, fanuc_csv):
    code, out, err = run(capsys, "identify", FANUC, fanuc_csv, "-o", tmp_path / "c.yaml", "--cv", "4", "--json")
    doc = json.loads(out)
    cv = doc["cross_validation"]
    assert code == 0, err
    assert cv["method"] == "4-fold" and cv["folds"] == 4 and cv["n"] == 24
    # 0.02 mm noise per component: held out above the in-sample fit, of the noise's size
    assert doc["residual"]["rms"] < cv["position"]["rms"] < 0.2 and cv["position"]["rms_se"] > 0
    code, text, err = run(capsys, "identify", FANUC, fanuc_csv, "-o", tmp_path / "c.yaml", "--cv", "loo")
    assert code == 0 and "cross-validation (loo, 24 folds) held-out position error" in text


def test_regularized_defaults_to_the_maximum_likelihood_lambda(capsys, tmp_path, fanuc_csv):
    """0.3 mm / 0.05 deg joint errors, 0.02 mm noise: the test rejects frames only, the weight is
    the likelihood's maximum and the fit uses it; the text line says how it was chosen."""
    code, out, err = run(capsys, "identify", FANUC, fanuc_csv, "-o", tmp_path / "c.yaml", "--formulation",
                         "regularized", "--json")
    doc = json.loads(out)
    assert code == 0, err
    c = doc["lambda_evidence"]
    assert not c["frames_only"] and c["rlrt"] > c["critical"] == pytest.approx(2.7055, abs=1e-4)
    assert doc["lambda"] == c["lam"] == c["ml_lambda"] and c["rule"] == EVIDENCE_RULE
    # scaled errors of 0.3 mm (lengths) and 0.97 mm (0.05 deg times L = 1114 mm): tau between the two
    assert (0.02 / 1.0) ** 2 / 3 < c["lam"] < 3 * (0.02 / 0.3) ** 2
    assert c["sigma2"] == pytest.approx(0.02 ** 2, rel=0.5)
    code, text, err = run(capsys, "identify", FANUC, fanuc_csv, "-o", tmp_path / "c.yaml", "--formulation",
                          "regularized")
    assert code == 0 and f"lambda {c['lam']:.4g} by maximum marginal likelihood" in text, (text, c)


def test_lambda_cv_is_cross_validated(capsys, tmp_path, fanuc_csv):
    code, out, err = run(capsys, "identify", FANUC, fanuc_csv, "-o", tmp_path / "c.yaml", "--formulation",
                         "regularized", "--lambda", "cv", "--json")
    doc = json.loads(out)
    assert code == 0, err
    c = doc["lambda_cv"]
    assert [s["lambda"] for s in c["scores"]] == list(CV_GRID) and doc["lambda"] == c["lambda"]
    sc = c["scores"]  # the paired 1-SE choice, kept when it beats frames only (the last) at 5 %
    best = min(range(len(sc)), key=lambda k: sc[k]["rms"])
    one_se = max(k for k in range(best, len(sc)) if sc[k]["vs_best"] <= ONE_SE * sc[k]["vs_best_se"])
    kept = sc[one_se]["vs_frames"] + FRAMES_Z * sc[one_se]["vs_frames_se"] < 0
    assert c["lambda"] == (sc[one_se]["lambda"] if kept else CV_GRID[-1]) and c["rule"] == CV_RULE
    # 0.3 mm / 0.05 deg joint errors, 0.02 mm noise: the data clearly ask for a weak prior
    assert c["lambda"] < CV_GRID[-1]


def test_prior_is_map_with_the_stated_noise(capsys, tmp_path, fanuc_csv):
    code, out, err = run(capsys, "identify", FANUC, fanuc_csv, "-o", tmp_path / "c.yaml", "--formulation",
                         "regularized", "--prior", "length=0.3,angle=0.05", "--sigma-position", "0.02", "--json")
    doc = json.loads(out)
    assert code == 0, err
    assert doc["prior"]["lambda"] == pytest.approx(0.02 ** 2) and doc["lambda"] == pytest.approx(0.02 ** 2)
    assert doc["prior"]["angle"] == pytest.approx(np.radians(0.05))


def test_bound_lengths_and_angles_separately(capsys, tmp_path, fanuc_csv):
    code, out, err = run(capsys, "identify", FANUC, fanuc_csv, "-o", tmp_path / "c.yaml", "--formulation", "bounded",
                         "--bound-length", "0.05", "--bound-angle", "5", "--json")
    doc = json.loads(out)
    assert code in (0, 3), err
    lengths = [v for n, v in doc["parameters"].items() if re.match(r"(d|a)\d", n)]
    angles = [v for n, v in doc["parameters"].items() if n.startswith(("theta", "alpha"))]
    assert max(map(abs, lengths)) <= 0.05 * (1 + 1e-6)  # lengths held at 0.05 mm, angles within 5 deg
    assert max(map(abs, angles)) <= 5 * (1 + 1e-6)
    assert max(map(abs, lengths)) == pytest.approx(0.05, rel=1e-4)  # the 0.3 mm errors push to the bound
    assert any("at their bounds" in w for w in doc["warnings"])


@pytest.mark.parametrize("opt", ["--bound-length", "--bound-angle"])
def test_a_bound_without_the_bounded_formulation_names_the_option_given(capsys, tmp_path, fanuc_csv, opt):
    code, _, err = run(capsys, "identify", FANUC, fanuc_csv, "-o", tmp_path / "c.yaml", opt, "0.05")
    assert code == 2 and err.count("\n") == 1 and f"option {opt}: only with --formulation bounded" in err, err


def test_limit_margin_reads_data_a_hair_outside_the_limits(capsys, tmp_path):
    urdf, data = TIAGO / "tiago_48_schunk.urdf", TIAGO / "qualysis_base_hand_calibration.csv"
    mapping = tmp_path / "map.yaml"
    mapping.write_text("joints: [torso_lift_joint, arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint, "
                       "arm_5_joint, arm_6_joint, arm_7_joint]\nposition: [x1, y1, z1]\nlength_unit: m\n"
                       "joint_unit: rad\n")
    argv = ["identify", urdf, data, "--chain", "base_footprint:wrist_ft_tool_link", "--mapping", mapping,
            "--base", "--tool", "--params", "frames", "-o", tmp_path / "c.yaml"]
    code, _, err = run(capsys, *argv)
    assert code == 2 and "row 3" in err and "torso_lift_joint" in err
    code, _, err = run(capsys, *argv, "--limit-margin", "0.001")
    assert code == 0, err
    assert load_robot(tmp_path / "c.yaml").joints[0].limits[1] == pytest.approx(0.35)  # the file's limit kept
