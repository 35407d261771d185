"""ISO 9283 accuracy (issue 21 items 4 and 6): a hand-computed example, an independent
computation, the calibrated model on a simulated robot with known errors, JSON, report, text.

The hand example: the planar 3R arm (metres, degrees; links 1 m), commanded at q = (0, 0, 0)
(tool at (3, 0, 0), R = I) and q = (90, 0, 0) (tool at (0, 3, 0), R = Rz(90 deg)), 3 cycles.
Attained positions and orientations (rotation vectors, rad):

====== ======================= =================== ======================== ===================
cycle  A position              A rotation          B position               B rotation
====== ======================= =================== ======================== ===================
1      (3.001, 0, 0)           (0.001, 0, 0)       (0, 3, 0.001)            (0, 0, pi/2 + 0.002)
2      (3.003, 0, 0)           (0.003, 0, 0)       (0, 3, 0.001)            (0, 0, pi/2 + 0.002)
3      (3.002, 0.003, 0)       (0.002, 0, 0)       (0, 3, 0.004)            (0, 0, pi/2 + 0.005)
====== ======================= =================== ======================== ===================

A: barycentre (3.002, 0.001, 0), so AP = sqrt(5) mm, AP_x = 2 mm, AP_y = 1 mm; distances from it
l = (sqrt 2, sqrt 2, 2) mm, mean (2 sqrt 2 + 2) / 3, S_l = (2 - sqrt 2) / sqrt 3, RP = mean + 3 S_l;
a = (1, 3, 2) mrad: AP_a = 2 mrad, RP_a = 3 mrad. B: barycentre (0, 3, 0.002), AP = AP_z = 2 mm,
l = (1, 1, 2) mm, mean 4/3, S_l = 1/sqrt 3, RP = 4/3 + sqrt 3 mm; c = (2, 2, 5) mrad: AP_c = 3 mrad,
RP_c = 3 sqrt 3 mrad. A -> B: D_c = 3 sqrt 2 m, D_j the per-cycle distances written out below.
"""
from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from optcal.accuracy import (distance_accuracy, iso9283_accuracy, orientation_deviations, pose_accuracy,
                             read_trials_csv)
from optcal.cli import main
from optcal.kinematics import kinematics_for
from optcal.kinematics.vectorized import fk
from optcal.model import ParameterLayout, kinematic_vector, load_robot, parse_robot, save_robot

from ..conftest import ROBOTS

PLANAR = ROBOTS / "planar_3r.yaml"
ZHANG = ROBOTS / "zhang2022_6r.yaml"
R2, R3 = math.sqrt(2.0), math.sqrt(3.0)
A_POS = [(3.001, 0.0, 0.0), (3.003, 0.0, 0.0), (3.002, 0.003, 0.0)]
B_POS = [(0.0, 3.0, 0.001), (0.0, 3.0, 0.001), (0.0, 3.0, 0.004)]
A_ROT = [(0.001, 0.0, 0.0), (0.003, 0.0, 0.0), (0.002, 0.0, 0.0)]
B_ROT = [(0.0, 0.0, math.pi / 2 + d) for d in (0.002, 0.002, 0.005)]


def approx(v):
    return pytest.approx(v, rel=1e-9, abs=1e-12)


def _hand_trials(path, orientation=True):
    head = "cycle,pose,q1,q2,q3,x,y,z" + (",rx,ry,rz" if orientation else "")
    rows = [head]
    for c in range(3):
        for pose, q, pos, rot in (("A", "0,0,0", A_POS[c], A_ROT[c]), ("B", "90,0,0", B_POS[c], B_ROT[c])):
            cells = [str(c + 1), pose, q, *(repr(v) for v in pos)] + ([repr(v) for v in rot] if orientation else [])
            rows.append(",".join(cells))
    path.write_text("\n".join(rows) + "\n")
    return path


def _run_json(capsys, argv):
    code = main(argv + ["--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)


def test_hand_computed_example(tmp_path, capsys):
    doc = _run_json(capsys, ["accuracy", str(PLANAR), str(_hand_trials(tmp_path / "t.csv"))])
    assert doc["units"] == {"length": "m", "angle": "deg"} and doc["measure"] == "pose"
    a, b = doc["poses"]
    assert (a["pose"], a["n"], b["pose"], b["n"]) == ("A", 3, "B", 3)
    assert a["AP"] == approx(math.sqrt(5.0) * 1e-3)
    assert (a["AP_x"], a["AP_y"], a["AP_z"]) == (approx(2e-3), approx(1e-3), approx(0.0))
    assert a["l_mean"] == approx((2 * R2 + 2) / 3 * 1e-3)
    assert a["S_l"] == approx((2 - R2) / R3 * 1e-3)
    assert a["RP"] == approx(((2 * R2 + 2) / 3 + R3 * (2 - R2)) * 1e-3)
    deg = math.degrees
    assert (a["AP_a"], a["AP_b"], a["AP_c"]) == (approx(deg(2e-3)), approx(0.0), approx(0.0))
    assert (a["RP_a"], a["RP_b"], a["RP_c"]) == (approx(deg(3e-3)), approx(0.0), approx(0.0))
    assert b["AP"] == approx(2e-3) and b["AP_z"] == approx(2e-3)
    assert b["RP"] == approx((4 / 3 + R3) * 1e-3)
    assert (b["AP_a"], b["AP_c"], b["RP_c"]) == (approx(0.0), approx(deg(3e-3)), approx(deg(3 * R3 * 1e-3)))
    (d,) = doc["distance"]
    D = [math.sqrt(3.001 ** 2 + 3.0 ** 2 + 0.001 ** 2), math.sqrt(3.003 ** 2 + 3.0 ** 2 + 0.001 ** 2),
         math.sqrt(3.002 ** 2 + 2.997 ** 2 + 0.004 ** 2)]
    mean = sum(D) / 3
    assert (d["from"], d["to"], d["n"]) == ("A", "B", 3)
    assert d["D_c"] == approx(3 * R2)
    assert d["AD"] == approx(mean - 3 * R2)
    assert d["RD"] == approx(3 * math.sqrt(sum((x - mean) ** 2 for x in D) / 2))
    assert (d["AD_x"], d["AD_y"], d["AD_z"]) == (approx(2e-3), approx(1e-3), approx(-2e-3))
    assert (d["AD_a"], d["AD_c"]) == (approx(deg(2e-3)), approx(deg(-3e-3)))
    assert (d["RD_a"], d["RD_c"]) == (approx(deg(3e-3)), approx(deg(3 * R3 * 1e-3)))
    assert any("3 cycles" in w for w in doc["warnings"])


def test_hand_example_text_table(tmp_path, capsys):
    """A metre/degree robot's table in mm / um and mdeg, no e-notation."""
    assert main(["accuracy", str(PLANAR), str(_hand_trials(tmp_path / "t.csv"))]) == 0
    out = capsys.readouterr().out
    assert "AP [mm]" in out and "RP [mm]" in out and "AP_a [mdeg]" in out
    assert not re.search(r"\d[eE][-+]?\d", out), out
    row_a = next(line for line in out.splitlines() if line.startswith("A "))
    assert row_a.split()[2:4] == ["2.236", "2.000"]  # AP = sqrt 5 mm, AP_x = 2 mm
    assert "warning: 3 cycles" in out


def test_position_only_file_has_no_orientation_keys(tmp_path, capsys):
    doc = _run_json(capsys, ["accuracy", str(PLANAR), str(_hand_trials(tmp_path / "t.csv", orientation=False))])
    assert doc["measure"] == "position" and "AP_a" not in doc["poses"][0] and "AD_a" not in doc["distance"][0]
    assert doc["poses"][0]["RP"] == approx(((2 * R2 + 2) / 3 + R3 * (2 - R2)) * 1e-3)


def test_orientation_angles_are_about_the_base_axes():
    """a, b, c are rotations about the measurement frame's axes, applied before the commanded
    orientation (R_j = exp([w]x) R_c), not about the tool's axes."""
    Rc = Rotation.from_euler("z", 90, degrees=True).as_matrix()
    Rj = Rotation.from_euler("x", 0.004).as_matrix() @ Rc  # about base x = the tool's -y here
    np.testing.assert_allclose(orientation_deviations(Rj[None], Rc), [[0.004, 0.0, 0.0]], atol=1e-15)


def _loop_pose(commanded, attained):
    """ISO 9283 7.2 written out with plain loops (the independent computation)."""
    n = len(attained)
    bar = [sum(p[i] for p in attained) / n for i in range(3)]
    ap = math.sqrt(sum((bar[i] - commanded[i]) ** 2 for i in range(3)))
    l = [math.sqrt(sum((p[i] - bar[i]) ** 2 for i in range(3))) for p in attained]
    lm = sum(l) / n
    s = math.sqrt(sum((x - lm) ** 2 for x in l) / (n - 1))
    return ap, lm + 3 * s


def test_library_matches_a_plain_loop_computation():
    rng = np.random.default_rng(3)
    ca, cb = rng.normal(size=3) * 100, rng.normal(size=3) * 100
    A, B = ca + rng.normal(size=(7, 3)) * 0.1 + 0.3, cb + rng.normal(size=(7, 3)) * 0.1
    p = pose_accuracy("A", ca, A)
    ap, rp = _loop_pose(ca.tolist(), A.tolist())
    assert (p.AP, p.RP) == (approx(ap), approx(rp))
    d = distance_accuracy("A", "B", ca, cb, A, B)
    D = [math.dist(a, b) for a, b in zip(A.tolist(), B.tolist())]
    mean = sum(D) / 7
    assert d.AD == approx(mean - math.dist(ca.tolist(), cb.tolist()))
    assert d.RD == approx(3 * math.sqrt(sum((x - mean) ** 2 for x in D) / 6))
    assert d.AD != approx(math.dist(A.mean(0).tolist(), B.mean(0).tolist()) - math.dist(ca.tolist(), cb.tolist()))


def test_commanded_position_is_the_casadi_forward_kinematics(tmp_path):
    """Commanded poses of a robot with base and tool frames: the numpy FK the command uses equals
    the CasADi kinematics."""
    doc = load_robot(ZHANG)
    robot = parse_robot({"name": "framed", "convention": "dh", "units": {"length": "mm", "angle": "deg"},
                         "joints": [{"type": j.type, "d": j.d, "theta": math.degrees(j.theta), "a": j.a,
                                     "alpha": math.degrees(j.alpha), "limits": [-170, 170]} for j in doc.joints],
                         "base": {"xyz": [10, -20, 300], "rpy": [1, 2, 30]},
                         "tool": {"xyz": [0, 5, 120], "rpy": [0, 90, 0]}}, "framed")
    q = np.radians([[0, -20, 10, 0, 40, 0], [25, -35, 20, 15, 50, -20]])
    save_robot(robot, tmp_path / "framed.yaml")
    trials = tmp_path / "t.csv"
    T = fk(robot, q, kinematic_vector(robot))
    lines = ["cycle,pose,q1,q2,q3,q4,q5,q6,x,y,z"]
    for c in (1, 2):
        for k in range(2):
            lines.append(",".join([str(c), f"P{k}", *(repr(float(v)) for v in np.degrees(q[k])),
                                   *(repr(float(v)) for v in T[k, :3, 3] + 0.01 * c)]))
    trials.write_text("\n".join(lines) + "\n")
    result = iso9283_accuracy(read_trials_csv(trials, robot), robot)
    ref = kinematics_for(robot, base=True, tool=True).positions(q, kinematic_vector(robot))
    np.testing.assert_allclose([p.commanded for p in result.poses], ref, rtol=0, atol=1e-9)
    assert result.poses[0].AP == approx(0.015 * R3)  # barycentre offset (0.015, 0.015, 0.015)


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    """Zhang robot with known errors (the truth, saved as CAL) measured in 5 cycles x 4 poses."""
    tmp = tmp_path_factory.mktemp("iso9283")
    nominal = load_robot(ZHANG)
    layout = ParameterLayout.for_robot(nominal)
    dp = np.zeros(layout.n)
    for name, value in {"d1": 0.8, "a2": 0.6, "theta2": math.radians(0.05), "alpha3": math.radians(0.03)}.items():
        dp[layout.index(name)] = value
    truth = layout.apply(dp)
    save_robot(truth, tmp / "cal.yaml")
    q_deg = np.array([[0, -20, 10, 0, 40, 0], [25, -35, 20, 15, 50, -20], [-25, -5, 0, -15, 30, 20],
                      [25, 0, 25, 30, 20, 40]], dtype=float)
    T = fk(truth, np.radians(q_deg), kinematic_vector(truth))
    rng = np.random.default_rng(21)
    lines = ["cycle,pose,q1,q2,q3,q4,q5,q6,x,y,z"]
    for c in range(1, 6):
        for k in range(4):
            pos = T[k, :3, 3] + rng.normal(0.0, 0.005, 3)
            lines.append(",".join([str(c), f"P{k + 1}", *(repr(float(v)) for v in q_deg[k]), *(repr(float(v)) for v in pos)]))
    (tmp / "trials.csv").write_text("\n".join(lines) + "\n")
    return tmp


def test_calibrated_model_on_a_simulated_robot(simulated, capsys):
    out = simulated / "report"
    (out / "figures").mkdir(parents=True)
    (out / "figures" / "stale.png").write_bytes(b"old")  # an earlier set: replaced as a whole
    (out / "report.md").write_text("old report")
    doc = _run_json(capsys, ["accuracy", str(ZHANG), str(simulated / "trials.csv"),
                             "--calibrated", str(simulated / "cal.yaml"), "--report", str(out)])
    assert set(doc) >= {"robot", "poses", "distance", "calibrated", "units", "warnings", "report"}
    assert set(doc["calibrated"]) == {"robot", "poses", "distance"}
    keys = {"pose", "n", "AP", "AP_x", "AP_y", "AP_z", "RP", "l_mean", "S_l", "commanded", "barycentre"}
    assert all(set(p) == keys for p in doc["poses"] + doc["calibrated"]["poses"])
    assert all(set(d) == {"from", "to", "n", "AD", "RD", "D_c", "D_mean", "AD_x", "AD_y", "AD_z"}
               for d in doc["distance"])
    assert [(d["from"], d["to"]) for d in doc["distance"]] == [("P1", "P2"), ("P2", "P3"), ("P3", "P4")]
    for nom, cal in zip(doc["poses"], doc["calibrated"]["poses"]):
        assert nom["AP"] > 0.5 and cal["AP"] < 0.02 and cal["AP"] < nom["AP"] / 30  # noise 5 um, n = 5
        assert cal["RP"] == nom["RP"]  # repeatability does not depend on the model
    assert max(abs(d["AD"]) for d in doc["calibrated"]["distance"]) < 0.02
    assert sorted(p.name for p in out.iterdir()) == ["figures", "report.md", "results.json"]
    assert sorted(p.name for p in (out / "figures").iterdir()) == ["attained_points.png", "pose_accuracy.png"]
    assert json.loads((out / "results.json").read_text())["calibrated"]["poses"] == doc["calibrated"]["poses"]
    from matplotlib.image import imread

    for name in ("pose_accuracy.png", "attained_points.png"):
        img = imread(out / "figures" / name)
        assert img.shape[0] > 200 and img.shape[1] > 300 and img[..., :3].std() > 0.05, name
    text = (out / "report.md").read_text()
    assert "## Calibrated model" in text and "figures/attained_points.png" in text
    assert not re.search(r"\d[eE][-+]?\d", text)


def test_calibrated_with_other_joint_count_is_one_line(simulated, capsys):
    code = main(["accuracy", str(ZHANG), str(simulated / "trials.csv"), "--calibrated", str(PLANAR)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert "calibrated robot file" in err[0] and "planar_3r.yaml" in err[0] and "3 joints" in err[0]


def test_report_refuses_a_study_folder(simulated, capsys, tmp_path):
    (tmp_path / "calibrated.yaml").write_text("kept")
    code = main(["accuracy", str(ZHANG), str(simulated / "trials.csv"), "--report", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "holds a study's outputs ('calibrated.yaml')" in err[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["calibrated.yaml"]
    assert (tmp_path / "calibrated.yaml").read_text() == "kept"


def test_accuracy_package_names_resolve_lazily():
    import optcal.accuracy as pkg

    assert pkg.read_trials_csv is read_trials_csv and pkg.iso9283_accuracy is iso9283_accuracy
    with pytest.raises(AttributeError):
        pkg.no_such_name  # noqa: B018


def test_trials_file_is_read_once(tmp_path, monkeypatch):
    """The measurement columns and the cycle / pose columns come from one read of the file."""
    import os

    path = str(_hand_trials(tmp_path / "t.csv"))
    opened, real_open = [], os.open
    monkeypatch.setattr(os, "open", lambda p, *a, **k: (opened.append(str(p)), real_open(p, *a, **k))[1])
    trials = read_trials_csv(path, load_robot(PLANAR))
    assert opened.count(path) == 1 and trials.poses == ("A", "B") and trials.n_cycles == 3
