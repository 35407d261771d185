"""Every count option is bounded (issue 12): one line naming the option and its maximum, exit 2,
before any work (no MemoryError, no hang)."""
from __future__ import annotations


import pytest

from optcal import limits
from optcal.cli import main

from ..conftest import GOOD, ROBOTS

UR10E = ROBOTS / "ur10e.yaml"
R, D, C, P = (str(GOOD / n) for n in ("robot.yaml", "data.csv", "ur.conf", "problem.yaml"))

CASES = [
    (["run", P, "-o", "{out}/study", "--trials", str(limits.MAX_TRIALS + 1)], "--trials", limits.MAX_TRIALS),
    (["design", R, "--count", "25", "--candidates", str(limits.MAX_CANDIDATES + 1)], "--candidates",
     limits.MAX_CANDIDATES),
    (["design", R, "--count", str(limits.MAX_CANDIDATES + 1)], "--count", limits.MAX_CANDIDATES),
    (["design", R, "--count", "25", "--random-sets", "1000000000"], "--random-sets", limits.MAX_RANDOM_SETS),
    (["analyze", R, "--poses", "1000000000"], "--poses", limits.MAX_POSES),
    (["analyze", R, "--seed", "-1"], "--seed", limits.MAX_SEED),
    (["ur-import", C, "--nominal", str(UR10E), "-o", "{out}/x.yaml", "--samples", "1000000000"], "--samples",
     limits.MAX_SAMPLES),
    (["identify", R, D, "-o", "{out}/x.yaml", "--max-iter", str(limits.MAX_ITERATIONS + 1)], "--max-iter",
     limits.MAX_ITERATIONS),
    (["identify", R, D, "-o", "{out}/x.yaml", "--formulation", "regularized", "--lambda", "1e308"], "--lambda",
     "1e+09"),
    (["identify", R, D, "-o", "{out}/x.yaml", "--loss", "huber", "--loss-scale", "1e300"], "--loss-scale", "1e+09"),
]


@pytest.mark.parametrize("argv,option,maximum", CASES, ids=[f"{c[0][0]}{c[1]}" for c in CASES])
def test_count_options_are_bounded(tmp_path, capsys, argv, option, maximum):
    code = main([a.format(out=tmp_path) for a in argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and option in err[0] and str(maximum) in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_measurement_rows_are_bounded(tmp_path, monkeypatch):
    from optcal.data import csv_io
    from optcal.errors import DataError
    from optcal.model import load_robot

    monkeypatch.setattr(csv_io, "MAX_MEASUREMENTS", 5)
    with pytest.raises(DataError, match=r"measurement file .*data.csv': 12 data rows, at most 5"):
        csv_io.read_measurements_csv(D, load_robot(R))


def test_pose_file_rows_are_bounded(tmp_path, monkeypatch):
    from optcal.data import poses_csv
    from optcal.errors import DataError
    from optcal.model import load_robot

    path = tmp_path / "poses.csv"
    path.write_text("q1,q2,q3,q4,q5,q6\n" + "0,0,0,0,0,0\n" * 4)
    monkeypatch.setattr(poses_csv, "MAX_CANDIDATES", 3)
    with pytest.raises(DataError, match=r"pose file .*poses.csv': 4 rows, at most 3 poses"):
        poses_csv.read_poses_csv(path, load_robot(R))
